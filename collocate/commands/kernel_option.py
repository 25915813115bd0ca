"""The ``--kernels auto|vm|compiled`` option (and its older spelling ``--compile-kernels``) of the commands that
solve: how the per-point derivative kernels are evaluated
(:data:`collocate.model.kernels.KERNEL_MODES`)."""

from __future__ import annotations

from ..model.kernels import KERNEL_MODES


def add_kernel_option(parser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--kernels", choices=KERNEL_MODES, default=None,
                       help="per-point derivative kernels: 'auto' (default, or $COLLOCATE_KERNELS): compiled C when "
                            "the model family's are cached, else CasADi's SX VM while they are built in the "
                            "background for the next solve; 'vm': the VM only; 'compiled': compile now when not "
                            "cached (minutes). Cache: $COLLOCATE_CACHE or ~/.cache/collocate")
    group.add_argument("--compile-kernels", dest="kernels", action="store_const", const="compiled",
                       help="the same as --kernels compiled")

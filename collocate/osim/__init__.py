"""OpenSim ``.osim`` import internals (see :mod:`collocate.osim_import` for the public API and
``docs/osim-import.md`` for what is imported and how).

* :mod:`.osimxml` — XML parsing that keeps line numbers for error messages;
* :mod:`.functions` — OpenSim function evaluation (Constant, LinearFunction, SimmSpline, …) and quartic fits;
* :mod:`.joints` — OpenSim joints → MuJoCo body offsets, joints and couplings;
* :mod:`.mjcf_writer` — the MJCF text.
"""

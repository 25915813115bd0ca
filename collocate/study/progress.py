"""Study progress: a live bar on a terminal (tqdm: done / running / failed, elapsed, ETA), otherwise one plain line
per finished job."""

from __future__ import annotations

import sys
import time

from tqdm import tqdm


class Progress:
    """Counts jobs as they start and finish; ``live``: a tqdm bar on stderr, else lines on stdout."""

    def __init__(self, total: int, live: bool):
        self.total, self.live, self.running, self.failed, self.done = total, live, 0, 0, 0
        self.t0 = time.perf_counter()
        self.bar = tqdm(total=total, unit="job", file=sys.stderr, dynamic_ncols=True) if live else None

    def started(self) -> None:
        self.running += 1
        self._show()

    def finished(self, record: dict, ran: bool = False) -> None:
        """A job's record is in; ``ran``: it was one of the running jobs (not cached, not refused)."""
        self.running -= ran
        self.done += 1
        self.failed += record["status"] != "success"
        if self.bar is not None:
            self.bar.update(1)
            self._show()
        else:
            label = "/".join([record["participant"], record["trial"], record["problem"]])
            if record.get("variant"):
                label += " " + ", ".join(f"{k}={v}" for k, v in record["variant"].items())
            how = "cached" if record.get("cached") else f"{record.get('seconds', 0.0):.1f} s"
            print(f"[{self.done}/{self.total}] {label}: {record['status']} ({how}; elapsed "
                  f"{time.perf_counter() - self.t0:.0f} s)", flush=True)

    def _show(self) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"done {self.done}, running {self.running}, failed {self.failed}")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

"""Study progress, from the start: a live bar on a terminal (tqdm: done / total, queued / running / failed,
elapsed, ETA; redrawn every second), otherwise plain lines on stdout: one when the study starts, one when a job
starts and one when a job ends, each with the counts and the elapsed time."""

from __future__ import annotations

import sys
import threading
import time

from tqdm import tqdm

#: s between redraws of the live bar (its elapsed time moves while a long job runs)
REFRESH_S = 1.0


class Progress:
    """Counts jobs as they start and finish; ``live``: a tqdm bar on stderr, else lines on stdout."""

    def __init__(self, total: int, live: bool):
        self.total, self.live, self.running, self.failed, self.done = total, live, 0, 0, 0
        self.t0 = time.perf_counter()
        self.bar = tqdm(total=total, unit="job", file=sys.stderr, dynamic_ncols=True) if live else None
        self._stop = threading.Event()
        self._ticker = None
        if self.bar is not None:
            self._show()
            self._ticker = threading.Thread(target=self._tick, name="study-progress", daemon=True)
            self._ticker.start()

    @property
    def queued(self) -> int:
        return self.total - self.running - self.done

    def counts(self) -> str:
        """"queued 10, running 2, done 0, failed 0; elapsed 3 s"."""
        return (f"queued {self.queued}, running {self.running}, done {self.done}, failed {self.failed}; elapsed "
                f"{time.perf_counter() - self.t0:.0f} s")

    def begin(self, name: str, workers: int) -> None:
        """The study starts: its name, jobs and workers with the counts (a line, or the bar's description)."""
        if self.bar is not None:
            self.bar.set_description_str(f"study {name}")
            self._show()
        else:
            print(f"study {name}: {self.total} jobs on {workers} worker(s): {self.counts()}", flush=True)

    def started(self, label: str = "") -> None:
        """A job was handed to a worker; ``label``: its name (participant/trial/problem[/variant])."""
        self.running += 1
        if self.bar is not None:
            self._show()
        else:
            print(f"[{self.done}/{self.total}] {label or 'a job'}: started ({self.counts()})", flush=True)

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
            print(f"[{self.done}/{self.total}] {label}: {record['status']} ({how}; {self.counts()})", flush=True)

    def _show(self) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"queued {self.queued}, done {self.done}, running {self.running}, "
                                     f"failed {self.failed}")

    def _tick(self) -> None:
        while not self._stop.wait(REFRESH_S):
            self.bar.refresh()

    def close(self) -> None:
        self._stop.set()
        if self._ticker is not None:
            self._ticker.join()
        if self.bar is not None:
            self.bar.close()

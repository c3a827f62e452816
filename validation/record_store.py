"""Finished builds kept on disk, so that an interrupted study resumes where it stopped.

The full validation profile is thousands of builds (hours on a laptop); ``scarlet
compare`` of a large config can be long too. Every finished build's
:class:`~scarlet_validation.runs.RunRecord` is written to ``OUT/records/<key>.json`` as soon as
it finishes; running the same study into the same folder again reuses them and grows
only the rest. The key hashes everything that decides the result: the package version,
the config document, the backend setting, the seed, the envelopes and the checks asked
for. Failed builds are not kept (they are retried).
"""

from __future__ import annotations

import dataclasses
import shutil
import warnings
from pathlib import Path

import scarlet
from scarlet.errors import ScarletError, ScarletWarning
from scarlet.files.cache import cache_key
from scarlet.files.json_read import read_json, write_checked_json
from scarlet_validation.run_types import RunRecord, RunSpec

#: Sub-folder of a report folder that holds the finished builds.
FOLDER_NAME = "records"


def spec_key(spec: RunSpec) -> str:
    """Hash of everything that decides the outcome of a build."""
    return cache_key(
        "validation-run",
        scarlet.__version__,
        spec.group,
        spec.setting.backend,
        spec.setting.options,
        spec.seed,
        spec.document,
        spec.base_dir,
        spec.envelopes,
        spec.measure_overlap,
        spec.check_repeat,
        spec.save_dir,
    )


class RecordStore:
    """A folder of finished builds' records.

    Parameters
    ----------
    folder
        Where the records live (created on the first save).
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.hits = 0
        self.seconds_reused = 0.0

    @classmethod
    def of_report(cls, report_dir: str | Path, fresh: bool = False) -> RecordStore:
        """The store of a report folder (``report_dir/records``), emptied if ``fresh``."""
        store = cls(Path(report_dir) / FOLDER_NAME)
        if fresh:
            store.clear()
        return store

    def path(self, spec: RunSpec) -> Path:
        """The file of ``spec``'s record."""
        return self.folder / f"{spec_key(spec)}.json"

    def load(self, spec: RunSpec) -> RunRecord | None:
        """The stored record of ``spec``, or ``None`` (not run yet, or damaged).

        A damaged record (truncated, or its checksum does not match) is reported in one
        line (a :class:`~scarlet.errors.ScarletWarning`) and its build is run again.
        Counts the records found (:attr:`hits`) and the build time they save
        (:attr:`seconds_reused`).
        """
        path = self.path(spec)
        if not path.is_file():
            return None
        try:
            record = RunRecord(**read_json(path, "a stored validation record"))
        except (ScarletError, TypeError) as exc:
            warnings.warn(f"{exc}; running that build again", ScarletWarning, 2)
            return None
        self.hits += 1
        self.seconds_reused += record.total_seconds
        return record

    def save(self, spec: RunSpec, record: RunRecord) -> None:
        """Keep a finished record (atomically); failed records are not kept."""
        if not record.ok:
            return
        # NaN and infinity (not measured, counts differ) round-trip through Python's JSON.
        write_checked_json(self.path(spec), dataclasses.asdict(record), allow_nan=True)

    def clear(self) -> None:
        """Forget every stored record."""
        shutil.rmtree(self.folder, ignore_errors=True)

"""Input hashing once per process (``pipeline.base.input_sha256``): the same digest as a fresh hash, a changed file
hashed again, a file written moments ago never taken from the memo."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from imupipe.pipeline import base


def _counting(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    calls: list[str] = []
    real = base.sha256_file

    def counted(path: str | Path) -> str:
        calls.append(str(path))
        return real(path)

    monkeypatch.setattr(base, "sha256_file", counted)
    monkeypatch.setattr(base, "_INPUT_DIGESTS", {})
    return calls


def test_a_settled_file_is_hashed_once_and_its_digest_is_its_content(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _counting(monkeypatch)
    monkeypatch.setattr(base, "_RACY_NS", 0)  # the file counts as settled at once
    f = tmp_path / "a.txt"
    f.write_bytes(b"PacketCounter\tAcc_X\n1\t0.5\n")
    first, second = base.input_sha256(f), base.input_sha256(f)
    assert first == second == hashlib.sha256(f.read_bytes()).hexdigest()
    assert len(calls) == 1
    assert not base.input_changed(f, first)


def test_an_appended_or_replaced_file_is_hashed_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _counting(monkeypatch)
    monkeypatch.setattr(base, "_RACY_NS", 0)
    f = tmp_path / "a.txt"
    f.write_bytes(b"1\t0.5\n")
    digest = base.input_sha256(f)
    with open(f, "ab") as fh:  # the recorder appends a row
        fh.write(b"2\t0.6\n")
    assert base.input_changed(f, digest)
    assert base.input_sha256(f) == hashlib.sha256(b"1\t0.5\n2\t0.6\n").hexdigest()
    g = tmp_path / "b.txt"
    g.write_bytes(b"1\t0.7\n")  # same size, other bytes, another inode
    os.replace(g, f)
    assert base.input_sha256(f) == hashlib.sha256(b"1\t0.7\n").hexdigest()
    assert len(calls) == 3  # the first hash, one after the append (then from the memo), one after the rename


def test_a_file_written_moments_ago_is_hashed_every_time(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _counting(monkeypatch)  # _RACY_NS as shipped: a file changed within it is never remembered
    f = tmp_path / "a.txt"
    f.write_bytes(b"1\t0.5\n")
    digest = base.input_sha256(f)
    f.write_bytes(b"1\t0.6\n")  # same size, same inode, maybe the same coarse file-time tick
    assert base.input_changed(f, digest)
    assert len(calls) == 2


def test_a_missing_input_counts_as_changed(tmp_path: Path) -> None:
    assert base.input_changed(tmp_path / "gone.txt", "0" * 64)

"""Cached files carry their content hash: a damaged one is computed again, an unhashed one is
refused with what to do, and an interrupted write never leaves a file without its hash."""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
import pytest

from replica._project import file_sha256
from replica.experiments import cache, ch5
from replica.experiments.cache import DamagedCacheWarning, UnsealedCacheError


def test_a_written_file_checks_and_a_changed_one_is_damaged(tmp_path):
    path = cache.write(tmp_path / "sub" / "x.npy", lambda tmp: np.save(tmp, np.arange(5)))
    assert path == tmp_path / "sub" / "x.npy" and cache.check(path)
    assert cache.digest_path(path).read_text().strip() == file_sha256(path)
    assert sorted(p.name for p in path.parent.iterdir()) == ["x.npy", "x.npy.sha256"]
    np.testing.assert_array_equal(np.load(path), np.arange(5))
    path.write_bytes(path.read_bytes()[:-8])                       # truncated from outside
    with pytest.warns(DamagedCacheWarning, match="x.npy is damaged"):
        assert not cache.check(path)
    assert not cache.check(tmp_path / "absent.npy")                # absent: compute it


def test_a_file_without_a_hash_is_refused_until_sealed(tmp_path):
    np.save(tmp_path / "old.npy", np.ones(3))
    with pytest.raises(UnsealedCacheError, match="old.npy has no recorded hash.*seal"):
        cache.check(tmp_path / "old.npy")
    assert cache.seal(tmp_path) == [tmp_path / "old.npy"]
    assert cache.check(tmp_path / "old.npy") and cache.seal(tmp_path) == []
    (tmp_path / "ckpt-2").mkdir()                  # a checkpoint has its own manifest
    np.save(tmp_path / "ckpt-2" / "policy.npy", np.ones(3))
    assert cache.seal(tmp_path) == [] and cache.main(["check", str(tmp_path)]) == 0
    with pytest.raises(FileNotFoundError, match="no cache folder"):
        cache.seal(tmp_path / "nowhere")


def test_an_interrupted_write_leaves_no_file_without_its_hash(tmp_path):
    path = tmp_path / "x.npz"

    def dies(tmp):
        np.savez(tmp, a=np.ones(2))
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cache.write(path, dies)
    assert not path.exists() and not cache.check(path)
    assert list(tmp_path.iterdir()) == []               # nor a temporary file
    with pytest.raises(RuntimeError, match="wrote nothing"):
        cache.write(path, lambda tmp: None)
    # the hash is recorded before the move: a stop between the two leaves the old bytes under
    # the new hash, which check reports and the caller recomputes
    cache.write(path, lambda tmp: np.savez(tmp, a=np.zeros(2)))
    old = path.read_bytes()
    np.savez(tmp_path / "x.tmp.npz", a=np.ones(2))
    cache._put(cache.digest_path(path), file_sha256(tmp_path / "x.tmp.npz") + "\n")
    assert path.read_bytes() == old
    with pytest.warns(DamagedCacheWarning):
        assert not cache.check(path)


def test_the_chapters_maps_are_recomputed_when_damaged(tmp_path, monkeypatch):
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    path = ch5.runs._som_data_task("square", "smoke", 0)
    good = path.read_bytes()
    assert cache.check(path)
    path.write_bytes(good[:100])
    with pytest.warns(DamagedCacheWarning):
        again = ch5.runs._som_data_task("square", "smoke", 0)
    assert again == path and path.read_bytes() == good          # the same bytes, recomputed
    cache.digest_path(path).unlink()
    with pytest.raises(UnsealedCacheError):
        ch5.som_data("square", "smoke", 0)


def test_the_diagnostics_and_chapter_6_samples_are_recomputed_when_damaged(tmp_path,
                                                                         monkeypatch):
    from replica.experiments import ch5_diagnostics as diag
    from replica.experiments import ch6
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    first = diag.variant_samples("square", "model", "smoke", 0)
    (path,) = (tmp_path).rglob("samples_square_*.csv")
    good = path.read_bytes()
    assert cache.check(path)
    path.write_bytes(good[: len(good) // 2])
    with pytest.warns(DamagedCacheWarning):
        again = diag.variant_samples("square", "model", "smoke", 0)
    pd.testing.assert_frame_equal(again, first)
    assert path.read_bytes() == good
    recorded = ch6._record_task("square", "smoke", 0)
    assert recorded.suffix == ".csv" and cache.check(recorded)
    cache.digest_path(recorded).unlink()
    with pytest.raises(UnsealedCacheError):
        ch6.recorded_samples("square", "smoke", 0)


def test_the_command_line_seals_and_checks(tmp_path, capsys):
    np.save(tmp_path / "a.npy", np.ones(2))
    assert cache.main(["check", str(tmp_path)]) == 1
    assert "no hash" in capsys.readouterr().out
    assert cache.main(["seal", str(tmp_path)]) == 0
    assert "sealed 1 file(s)" in capsys.readouterr().out
    assert cache.main(["check", str(tmp_path)]) == 0
    (tmp_path / "a.npy").write_bytes(b"x")
    assert cache.main(["check", str(tmp_path)]) == 1
    assert "damaged:" in capsys.readouterr().out


def test_a_memoized_computation_is_read_back_not_recomputed(tmp_path, monkeypatch):
    from replica.experiments import ch5_cell

    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    job = (0.0, 4e-4, 2, 5.0, 0)
    path = ch5_cell._capture_task.memo_path(job)
    assert path.is_relative_to(tmp_path / "ch5" / "memo") and not path.exists()
    first = ch5_cell._capture_task(job)
    assert cache.check(path) and len(first) == 2

    def no_cell(*args, **kwargs):
        raise AssertionError("recomputed")

    monkeypatch.setattr(ch5_cell, "PegInHoleEnv", no_cell)
    assert ch5_cell._capture_task(job) == first                  # read back
    assert ch5_cell._capture_task.memo_path((0.0, 4e-4, 3, 5.0, 0)) != path
    with pytest.raises(AssertionError, match="recomputed"):
        ch5_cell._capture_task((0.0, 4e-4, 3, 5.0, 0))
    # an argument given by position or by name, or left to its default, is the same key
    from replica.experiments import ch5_diagnostics as D
    a = D.reading_spread.memo_path("square", 3, 2, seed=0)
    assert a == D.reading_spread.memo_path("square", n_poses=3, n_streams=2, seed=0)
    assert a != D.reading_spread.memo_path("square", 3, 2, seed=1)
    assert ch5_cell.correlation_survey.memo_path("smoke", 0) == \
        ch5_cell.correlation_survey.memo_path(mode="smoke")


def _stamp_other_kernels(folder):
    """A stamp in ``folder`` of kernels this process does not run."""
    import json
    folder.mkdir(parents=True, exist_ok=True)
    (folder / cache.KERNELS_FILE).write_text(json.dumps(
        {"numpy": "0", "simd": "baseline(X86_V2)", "key": "00000000"}))


def test_a_cache_folder_is_stamped_with_its_numpy_kernels_and_refused_on_others(
        tmp_path, monkeypatch):
    import json

    from replica._project import numeric_platform
    monkeypatch.setattr(cache, "_KERNELS_CHECKED", {})
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    folder = ch5.cache_dir("smoke")
    assert not folder.exists()                             # reading a path makes nothing
    assert cache.stamp_kernels(folder) == numeric_platform()  # a new folder: stamped
    assert json.loads((folder / cache.KERNELS_FILE).read_text()) == numeric_platform()
    assert cache.stamp_kernels(folder) == numeric_platform()  # the same kernels: kept
    assert ch5.cache_dir("smoke") == folder

    monkeypatch.setattr(cache, "_KERNELS_CHECKED", {})
    _stamp_other_kernels(folder)
    with pytest.raises(RuntimeError, match=r"computed on other NumPy kernels \(baseline\(X86_V2"
                                           r"\), kernels 00000000\).*NPY_DISABLE_CPU_FEATURES"
                                           r".*REPLICA_CACHE_DIR"):
        ch5.cache_dir("smoke")
    (folder / cache.KERNELS_FILE).write_text("{not json")
    with pytest.raises(RuntimeError, match="is not a kernels stamp.*delete it"):
        cache.stamp_kernels(folder)


def test_a_memoized_value_computed_on_other_kernels_is_refused(tmp_path, monkeypatch):
    from replica.experiments import ch5_cell
    monkeypatch.setattr(cache, "_KERNELS_CHECKED", {})
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    job = (0.0, 4e-4, 2, 5.0, 0)
    _stamp_other_kernels(ch5_cell._capture_task.memo_path(job).parent)

    def no_cell(*args, **kwargs):
        raise AssertionError("computed")

    monkeypatch.setattr(ch5_cell, "PegInHoleEnv", no_cell)
    with pytest.raises(RuntimeError, match="computed on other NumPy kernels"):
        ch5_cell._capture_task(job)


def test_other_kernels_are_resumed_only_when_allowed_and_then_recorded(tmp_path, monkeypatch):
    import json
    import warnings

    from replica._project import OtherKernelsWarning, numeric_platform
    monkeypatch.setattr(cache, "_KERNELS_CHECKED", {})
    _stamp_other_kernels(tmp_path)
    monkeypatch.setenv("REPLICA_ALLOW_OTHER_KERNELS", "yes")
    with pytest.raises(ValueError, match="REPLICA_ALLOW_OTHER_KERNELS must be '0' or '1', "
                                         "got 'yes'"):
        cache.stamp_kernels(tmp_path)
    monkeypatch.setenv("REPLICA_ALLOW_OTHER_KERNELS", "1")
    with pytest.warns(OtherKernelsWarning, match="kernels 00000000.*recorded in its stamp"):
        stamp = cache.stamp_kernels(tmp_path)
    assert stamp["key"] == "00000000" and stamp["also"] == [numeric_platform()]
    assert json.loads((tmp_path / cache.KERNELS_FILE).read_text()) == stamp
    monkeypatch.setattr(cache, "_KERNELS_CHECKED", {})
    monkeypatch.setenv("REPLICA_ALLOW_OTHER_KERNELS", "0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")                   # recorded: no second warning
        assert cache.stamp_kernels(tmp_path)["also"] == [numeric_platform()]


def test_a_copy_takes_whole_hashed_files_and_leaves_the_rest(tmp_path, capsys):
    src, dst = tmp_path / "src", tmp_path / "dst"
    for name in ("a", "damaged", "big"):
        cache.write(src / "ch5" / f"{name}.npy",
                    lambda t, n=name: np.save(t, np.zeros(1000 if n == "big" else 2)))
    (src / "ch5" / "damaged.npy").write_bytes(b"x")
    np.save(src / "ch5" / "unhashed.npy", np.ones(2))
    (src / "ch5" / "KERNELS.json").write_text('{"key": "k"}\n')
    (src / "ch5" / "b.tmp-1-ab.npy").write_bytes(b"partial")
    (src / "ch5" / "orphan.npy.sha256").write_text("0" * 64 + "\n")
    report = cache.copy(src, dst, max_bytes=1000)
    got = sorted(p.name for p in (dst / "ch5").iterdir())
    assert got == ["KERNELS.json", "a.npy", "a.npy.sha256"]
    assert cache.check(dst / "ch5" / "a.npy")
    assert report["large"] == [str(src / "ch5" / "big.npy")]
    assert report["damaged"] == [str(src / "ch5" / "damaged.npy")]
    assert report["unsealed"] == [str(src / "ch5" / "unhashed.npy")]
    # a second copy finds the same files; a different one there is a conflict, left alone,
    # and a damaged one there is replaced
    (dst / "ch5" / "KERNELS.json").write_text('{"key": "other"}\n')
    report = cache.copy(src, dst, max_bytes=1000)
    assert report["same"] == [str(dst / "ch5" / "a.npy")] and not report["copied"]
    assert report["conflict"] == [str(dst / "ch5" / "KERNELS.json")]
    assert (dst / "ch5" / "KERNELS.json").read_text() == '{"key": "other"}\n'
    (dst / "ch5" / "a.npy").write_bytes(b"y")
    with pytest.warns(DamagedCacheWarning):
        assert not cache.check(dst / "ch5" / "a.npy")
    assert cache.copy(src, dst, max_bytes=1000)["copied"] == [str(dst / "ch5" / "a.npy")]
    assert cache.check(dst / "ch5" / "a.npy")
    # the command line reports the same and fails on what it could not copy
    assert cache.main(["copy", str(src), str(tmp_path / "cli"), "--max-bytes", "1000"]) == 1
    out = capsys.readouterr().out
    assert "damaged: " in out and "unsealed: " in out and "2 copied" in out and "1 large" in out


def test_a_copy_into_its_own_folder_or_of_no_folder_is_refused(tmp_path):
    with pytest.raises(ValueError, match="lies inside the folder it copies"):
        cache.copy(tmp_path, tmp_path / "sub")
    with pytest.raises(FileNotFoundError, match="no cache folder"):
        cache.copy(tmp_path / "absent", tmp_path / "x")
    with pytest.raises(ValueError, match="max_bytes must be a non-negative int"):
        cache.copy(tmp_path, tmp_path.parent / "x", max_bytes=-1)


def test_a_graphs_log_is_merged_line_by_line(tmp_path):
    from replica.experiments import graph

    src, dst = tmp_path / "src", tmp_path / "dst"
    src.mkdir()
    log = src / "run_all_s0.csv"
    graph.run({("a",): graph.Task(print, ("a",))}, workers=1, progress=False, log=log)
    assert cache.copy(src, dst)["copied"] == [str(dst / log.name)]
    # another run adds to the log here, and one elsewhere to the copy: the next copy has both
    time.sleep(1.1)
    graph.run({("b",): graph.Task(print, ("b",))}, workers=1, progress=False, log=log)
    time.sleep(1.1)
    graph.run({("c",): graph.Task(print, ("c",))}, workers=1, progress=False,
              log=dst / log.name)
    assert cache.copy(src, dst)["copied"] == [str(dst / log.name)]
    merged = graph.read_log(dst / log.name)
    assert merged.task.tolist() == ["a", "c", "b"] and merged.run.nunique() == 3
    assert cache.copy(src, dst)["same"] == [str(dst / log.name)]

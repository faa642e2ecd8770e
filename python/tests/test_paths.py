"""Paths keel writes from Python (issue 37): keel.bench(out=...) on a folder keel does not own,
on /proc or too long is refused before the run (ValueError naming `out`, in well under a second
instead of after the 19 s suite); the user's files stay byte-identical; no lock file anywhere."""
import os
import resource
import time

import pytest

import keel


def _limit_memory():
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = 2 * 1024 ** 3  # the interpreter with keel loaded, far below the unbounded cases
    if hard == resource.RLIM_INFINITY or hard > cap:
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))


def _refused_fast(out, expected):
    """keel.bench('default', out=out) raises ValueError containing `expected` within 2 s."""
    _limit_memory()
    start = time.monotonic()
    with pytest.raises(ValueError) as e:
        keel.bench("default", out=out)
    assert time.monotonic() - start < 2.0, "refused only after running"
    assert expected in str(e.value), str(e.value)
    assert "\n" not in str(e.value)
    return str(e.value)


def test_bench_out_on_a_users_folder_is_refused_before_it_runs(tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_bytes(b"the user's notes\n")
    msg = _refused_fast(folder, "holds notes.txt and is not a report folder keel wrote")
    assert msg.endswith("choose another out"), msg
    assert (folder / "notes.txt").read_bytes() == b"the user's notes\n"
    assert sorted(os.listdir(tmp_path)) == ["mine"]
    assert sorted(os.listdir(folder)) == ["notes.txt"]


def test_bench_out_a_file_or_under_one_is_refused(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_bytes(b"data\n")
    _refused_fast(victim, "exists and is a file, not a report folder keel wrote")
    _refused_fast(victim / "sub", "cannot write a report there (Not a directory)")
    assert victim.read_bytes() == b"data\n"


def test_bench_out_under_proc_or_too_long_is_refused():
    _refused_fast("/proc/keel-no-such/b", "out: /proc/keel-no-such is on the kernel's proc")
    _refused_fast("/sys/keel/b", "is on the kernel's sysfs file system")
    _refused_fast("/tmp/" + "/".join(["d" * 200] * 20), "out: the report folder's path has")


def test_write_report_refuses_a_changed_page_and_keeps_it(tmp_path):
    d = tmp_path / "r"
    keel._keel._write_report(str(d), {"report.md": "# keel\n"})
    keel._keel._write_report(str(d), {"report.md": "# again\n"})  # keel's own: replaced
    assert (d / "report.md").read_text() == "# again\n"
    (d / "report.md").write_text("my edits\n")
    with pytest.raises(ValueError, match="holds report.md, which changed since keel wrote it"):
        keel._keel._write_report(str(d), {"report.md": "# keel\n"})
    assert (d / "report.md").read_text() == "my edits\n"
    assert sorted(p for p in os.listdir(tmp_path)) == ["r"]

"""The shared atomic writer: permissions like a plain open(), nothing half-written on failure."""

import os
import stat

import pytest

from parallel_robots._files import atomic_write


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_written_file_gets_the_umask_permissions_not_mkstemp_private_ones(tmp_path, mask):
    old = os.umask(mask)
    try:
        p = atomic_write(tmp_path / "out.txt", lambda fh: fh.write("x"), text=True)
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask
    assert p.read_text() == "x"
    assert _umask() == old


def test_a_failing_writer_leaves_the_old_file_and_no_temporary(tmp_path):
    p = tmp_path / "keep.bin"
    p.write_bytes(b"old")

    def boom(fh):
        fh.write(b"new, half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(p, boom)
    assert p.read_bytes() == b"old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["keep.bin"]


def test_check_output_file_probes_the_folder(tmp_path):
    """-o FILE is refused before any work where no file can be created, even when the permission bits say
    writable (root in /proc: the issue's `forces -o /proc/x.csv` computed first and failed after); a
    usable folder is left exactly as it was."""
    import os

    from parallel_robots._files import OutputError, check_output_file

    assert check_output_file(tmp_path / "out.csv", overwrite=False) == tmp_path / "out.csv"
    assert list(tmp_path.iterdir()) == []  # the probe is removed
    if os.path.isdir("/proc/self") and os.access("/proc", os.W_OK):
        with pytest.raises(OutputError, match="cannot create a file in /proc"):
            check_output_file("/proc/x.csv", overwrite=False)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.geteuid() != 0:  # root may write into a read-only folder: then the write would succeed too
            with pytest.raises(OutputError, match="not writable"):
                check_output_file(ro / "x.csv", overwrite=False)
        else:
            check_output_file(ro / "x.csv", overwrite=False)
            assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o700)

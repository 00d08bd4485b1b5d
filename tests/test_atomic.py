import os
import stat

import pandas as pd
import pytest

from coverage_ctrl._common.atomic import atomic_path, current_umask, write_csv, write_figure, write_text


@pytest.fixture
def umask():
    """Set the process umask for one test, and restore it."""
    old = os.umask(0o022)
    os.umask(old)
    yield lambda m: os.umask(m)
    os.umask(old)


def _mode(p):
    return stat.S_IMODE(p.stat().st_mode)


@pytest.mark.parametrize(("mask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_files_get_the_permissions_the_umask_gives(tmp_path, umask, mask, mode):
    import matplotlib.pyplot as plt

    umask(mask)
    assert current_umask() == mask
    fig, ax = plt.subplots()
    ax.plot([0, 1])
    written = [write_text(tmp_path / "a.txt", "x"), write_csv(tmp_path / "a.csv", pd.DataFrame({"a": [1]})),
               write_figure(tmp_path / "a.png", fig)]
    plt.close(fig)
    plain = tmp_path / "plain.txt"
    plain.write_text("x")  # what open() gives under the same umask
    for p in written:
        assert _mode(p) == _mode(plain) == mode, p


def test_replacing_a_file_is_still_atomic_and_keeps_the_umask_mode(tmp_path, umask):
    umask(0o022)
    target = write_text(tmp_path / "t.txt", "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        assert _mode(tmp) == 0o644
        raise RuntimeError("crash mid-write")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["t.txt"]  # no temporary left behind
    write_text(target, "new")
    assert target.read_text() == "new" and _mode(target) == 0o644

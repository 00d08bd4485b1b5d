import io

from coverage_ctrl._common.progress import Progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_terminal_gets_a_tqdm_bar_redrawn_in_place():
    out = _Terminal()
    with Progress(50, label="sim", stream=out, interval=0) as bar:
        for i in range(1, 51):
            bar.update(i)
    text = out.getvalue()
    assert "\r" in text and "sim: 100%" in text and "50/50" in text


def test_a_log_gets_few_whole_lines():
    out = io.StringIO()
    with Progress(10_000, label="sweep", stream=out, line_interval=3600) as bar:
        for i in range(1, 10_001):
            bar.update(i)
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert len(lines) == 2  # start and end; nothing in between within the line interval
    assert lines[0].startswith("sweep:   0%") and lines[1].startswith("sweep: 100%") and "10000/10000" in lines[1]


def test_disabled_draws_nothing_and_close_is_idempotent():
    for stream in (io.StringIO(), _Terminal()):
        bar = Progress(5, stream=stream, enabled=False)
        bar.update(5)
        bar.close()
        bar.close()
        assert stream.getvalue() == ""
    out = io.StringIO()
    bar = Progress(3, label="x", stream=out)
    bar.close()
    bar.close()
    assert len(out.getvalue().splitlines()) == 2

"""The progress bar: a few lines per stage on a log, redraws in place on a terminal."""

from __future__ import annotations

import io
import math

import pytest

from rotorfault.pipelines.progress import LINE_INTERVAL_S, ProgressBar


class FakeClock:
    """A clock that moves only when told to."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _lines(stream: io.StringIO) -> list[str]:
    return stream.getvalue().splitlines()


def test_a_log_gets_at_most_two_lines_for_100_rapid_updates_and_the_final_once():
    clock, log = FakeClock(), io.StringIO()
    bar = ProgressBar(100, label="evaluate", stream=log, clock=clock)
    for done in range(1, 101):
        clock.now += 0.01                  # 100 updates within one second
        bar.update(done)
    bar.update(100)                        # a repeated final update
    lines = _lines(log)
    assert 1 <= len(lines) <= 2
    assert [ln for ln in lines if "100/100 records" in ln] == [lines[-1]]
    assert "\r" not in log.getvalue()


def test_a_log_line_every_interval_at_most_and_never_the_same_count_twice():
    clock, log = FakeClock(), io.StringIO()
    bar = ProgressBar(1000, label="features", stream=log, clock=clock, interval=5.0)
    for done in range(1, 600):             # one update every 0.1 s for ~60 s
        clock.now += 0.1
        bar.update(done)
    lines = _lines(log)
    assert 10 <= len(lines) <= 12          # 60 s / 5 s
    counts = [ln.split("] ")[1].split("/")[0] for ln in lines]
    assert len(set(counts)) == len(counts)
    clock.now += 60
    bar.update(599)                        # moved since the last line: one more
    lines = _lines(log)
    assert lines[-1].split("] ")[1].startswith("599/1000")
    for _ in range(5):                     # then a stalled count: no new line however long
        clock.now += 60
        bar.update(599)
    assert _lines(log) == lines
    bar.update(1000)
    assert _lines(log)[-1].startswith("features [########################] 1000/1000")


def test_infinite_interval_writes_only_the_final_line():
    clock, log = FakeClock(), io.StringIO()
    bar = ProgressBar(10, stream=log, clock=clock, interval=math.inf, unit="files")
    for done in range(1, 11):
        clock.now += 100
        bar.update(done)
    assert len(_lines(log)) == 1 and "10/10 files" in log.getvalue()


def test_a_terminal_redraws_in_place_every_update():
    clock, tty = FakeClock(), FakeTerminal()
    bar = ProgressBar(3, label="score", stream=tty, clock=clock)
    for done in (1, 2, 3):
        clock.now += 0.001
        bar.update(done, "note")
    text = tty.getvalue()
    assert text.count("\r") == 3 and text.endswith("\n") and text.count("\n") == 1
    assert "1/3" in text and "3/3 records" in text and "  note" in text
    bar.update(3)
    assert tty.getvalue() == text


def test_rate_and_eta_come_from_the_clock():
    clock, log = FakeClock(), io.StringIO()
    bar = ProgressBar(40, stream=log, clock=clock, interval=0)
    clock.now += 10
    bar.update(20)
    assert "20/40 records  2.0 rec/s  ETA 00:00:10" in log.getvalue()


def test_the_default_interval_is_a_few_seconds():
    assert 1 <= LINE_INTERVAL_S <= 10
    assert ProgressBar(5, stream=io.StringIO()).interval == LINE_INTERVAL_S


@pytest.mark.parametrize("interval", [-1.0, math.nan, "soon"])
def test_a_bad_interval_is_refused(interval):
    with pytest.raises(ValueError, match="interval"):
        ProgressBar(5, stream=io.StringIO(), interval=interval)

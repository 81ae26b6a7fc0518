"""Progress lines of a batch of points: durations, ETA and the line mode used off a terminal."""

import io
import math

import pytest

from screwdoe.studies._progress import PointProgress, eta_seconds, format_duration


@pytest.mark.parametrize(
    "seconds, text",
    [(0, "0s"), (42.4, "42s"), (59.6, "1m00s"), (185, "3m05s"), (3599, "59m59s"), (3720, "1h02m")],
)
def test_durations_read_as_hours_minutes_seconds(seconds, text):
    assert format_duration(seconds) == text


def test_eta_is_time_per_finished_point_times_points_left():
    assert eta_seconds(60.0, 3, 27) == pytest.approx(60.0 / 3 * 24)
    assert eta_seconds(60.0, 27, 27) == 0.0
    assert math.isnan(eta_seconds(5.0, 0, 27))


class _Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_off_a_terminal_each_finished_point_writes_one_line_with_counts_and_eta():
    stream, clock = io.StringIO(), _Clock()
    progress = PointProgress(4, "design points", stream=stream, clock=clock)
    clock.now += 30.0
    progress.update(done=1, failed=0, running=2)
    clock.now += 30.0
    progress.update(done=1, failed=0, running=2)  # a retry: no point finished, no line
    progress.update(done=1, failed=1, running=1)
    clock.now += 65.0
    progress.update(done=3, failed=1, running=0)
    progress.close()
    assert stream.getvalue().splitlines() == [
        "screwdoe: design points 1/4 (done 1, failed 0, running 2), 30s elapsed, ETA 1m30s",
        "screwdoe: design points 2/4 (done 1, failed 1, running 1), 1m00s elapsed, ETA 1m00s",
        "screwdoe: design points 4/4 (done 3, failed 1, running 0), 2m05s elapsed, ETA 0s",
    ]


def test_a_stream_that_is_not_a_terminal_gets_lines_not_a_bar():
    class Pipe(io.StringIO):
        def isatty(self):
            return False

    stream = Pipe()
    progress = PointProgress(2, "confirmation", stream=stream)
    progress.update(done=1, failed=0, running=0)
    assert "\r" not in stream.getvalue()
    assert stream.getvalue().startswith("screwdoe: confirmation 1/2 (done 1, failed 0, running 0)")


def test_a_terminal_gets_the_bar():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    stream = Terminal()
    progress = PointProgress(2, "design points", stream=stream)
    progress.update(done=1, failed=0, running=1)
    progress.close()
    assert "\r" in stream.getvalue() and "1/2" in stream.getvalue()
    assert "screwdoe: design points" not in stream.getvalue()

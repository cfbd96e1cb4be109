"""Progress on stderr: plain lines (periodic and final) when stderr is not a terminal, nothing when silent."""

from __future__ import annotations

from densetnt_rt import progress
from densetnt_rt.progress import Progress


def test_a_log_gets_one_summary_line_at_the_end(capsys):
    assert list(Progress(range(3), "predicting", unit="scenes")) == [0, 1, 2]
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("predicting 3/3 ") and "scenes/s" in lines[0]
    assert "\r" not in lines[0] and "#" not in lines[0]


def test_a_log_gets_periodic_lines_on_long_work(capsys, monkeypatch):
    monkeypatch.setattr(progress, "LOG_EVERY_S", 0.0)
    bar = Progress([], "epoch 1/3", total=4, unit="samples")
    for _ in range(4):
        bar._last_draw = 0.0  # let every advance draw
        bar.note = "loss 1.000"
        bar.advance()
    bar.close()
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 5 and lines[1].startswith("epoch 1/3 2/4 ") and "loss 1.000" in lines[1]


def test_silent_progress_writes_nothing(capsys):
    list(Progress(range(3), "rank 1", silent=True))
    assert capsys.readouterr().err == ""


def test_a_resumed_bar_starts_where_the_run_stopped_and_rates_only_the_new_work(capsys):
    bar = Progress([], "epoch 2/3", total=10, unit="samples", done=6)
    bar.advance(4)
    bar.start -= 2.0  # two seconds for the 4 new samples: 2 samples/s, not 10 / 2
    assert abs(bar.rate - 2.0) < 0.1
    bar.close()
    assert capsys.readouterr().err.splitlines()[-1].startswith("epoch 2/3 10/10 2.0 samples/s")

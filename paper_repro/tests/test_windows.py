"""Windows from the words and the trace (issue 19 item 5): contact onset from the measured force,
disturbance edges from the logged disturbance, the declared recovery lengths."""
from __future__ import annotations

import numpy as np
import pytest

from core.errors import InvalidParameter
from paper_repro import windows
from paper_repro.sweep.space import load_space


def _trace():
    t = np.arange(0.0, 30.0, 2e-3)
    f = np.where(t >= 0.02, 25.0, 0.03)  # sensor noise level before contact, then pressing
    d = np.where(((t >= 7.0) & (t < 9.0)) | ((t >= 26.5) & (t < 28.0)), 20.0, 0.0)
    return t, f, d


def test_events_come_from_the_trace():
    t, f, d = _trace()
    assert windows.contact_onset(t, f) == pytest.approx(0.02)
    (a1, b1), (a2, b2) = windows.edges(t, d)
    assert (a1, b1, a2, b2) == pytest.approx((7.0, 9.0, 26.5, 28.0))
    ex = windows.exclude(t, f, d, 1.0)
    assert ex[0] == pytest.approx([0.0, 1.02]) and ex[1] == pytest.approx([7.0, 10.0])
    with pytest.raises(ValueError, match="no contact"):
        windows.contact_onset(t, np.zeros_like(t))


def test_recovery_lengths_are_the_declared_axis():
    ax = load_space().axis("recovery_window")
    assert ax.options == tuple(windows.option(r) for r in windows.RECOVERY_OPTIONS)
    assert windows.recovery_of(ax.literal) == windows.RECOVERY_LITERAL
    with pytest.raises(InvalidParameter):
        windows.recovery_of("3s")


def test_headline_reports_a_window_sensitive_claim():
    from paper_repro.verdict import window_lines

    rows = [{"claim_id": "abstract.tracking_error", "backend": "reference", "variant": v, "verdict": vd}
            for v, vd in (("primary", "deviates"), ("recovery_0.5s", "deviates"), ("recovery_2s", "reproduced"))]
    lines = window_lines(rows)
    assert any("reproduces only with a recovery of 2s" in x for x in lines)
    assert window_lines([{**r, "verdict": "deviates"} for r in rows]) == []


def test_recovery_rows_take_their_events_from_the_logged_disturbance():
    t, f, d = _trace()
    (e1, n1), (e2, n2) = windows.recoveries(t, d)
    assert (e1, e2) == pytest.approx((9.0, 28.0))  # the falling edges
    assert n1 == pytest.approx(26.498) and n2 == pytest.approx(t[-1])  # last sample before the next onset / end
    d2 = np.where((t >= 7.5) & (t < 8.0), 5.0, 0.0)  # a shifted, shorter disturbance moves the event
    assert windows.recoveries(t, d2) == [pytest.approx((8.0, t[-1]))]

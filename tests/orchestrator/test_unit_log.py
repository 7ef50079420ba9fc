"""The units' log messages (gearcosim.cosim.unit_log): once per distinct text with a count, by level,
bounded; the command line's ``--log-level`` choices are the module's levels."""

from __future__ import annotations

import math

import pytest
from gearcosim.commands._args import LOG_LEVELS
from gearcosim.cosim.unit_log import LEVELS, UnitLog, merge, status_name


def test_a_message_repeated_every_step_is_one_entry_with_a_count_and_its_time_span():
    log = UnitLog("gear")
    for k in range(640):
        log.add(k * 1e-5, 1, "logStatusWarning", "gear: RK4 sub-step too long")
    (m,) = log.messages()
    assert (m.count, m.time, m.last_time) == (640, 0.0, pytest.approx(639e-5))
    assert m.line() == "gear [warning, t = 0 s] RK4 sub-step too long (x 640)"  # its own name once
    assert m.note() == ("gear [warning, logStatusWarning, t = 0 .. 0.00639 s] RK4 sub-step too long (x 640)")
    assert m.as_dict() == {
        "unit": "gear",
        "time": 0.0,
        "last_time": pytest.approx(639e-5),
        "status": "warning",
        "category": "logStatusWarning",
        "message": "gear: RK4 sub-step too long",
        "count": 640,
    }


def test_the_same_text_at_another_status_or_category_is_another_entry():
    log = UnitLog("u")
    log.add(0.0, 1, "logStatusWarning", "x")
    log.add(0.0, 3, "logStatusError", "x")
    log.add(0.0, 1, "other", "x")
    assert [(m.status, m.category) for m in log.messages()] == [
        ("warning", "logStatusWarning"),
        ("error", "logStatusError"),
        ("warning", "other"),
    ]


@pytest.mark.parametrize(
    ("level", "shown"),
    [
        ("debug", ["debug", "ok", "warning", "discard", "error", "fatal"]),
        ("info", ["ok", "warning", "discard", "error", "fatal"]),
        ("warning", ["warning", "discard", "error", "fatal"]),
        ("error", ["error", "fatal"]),
    ],
)
def test_the_level_filters_by_status_and_a_debug_category(level, shown):
    log = UnitLog("u")
    log.add(0.0, 0, "logDebug", "debug")
    for status in (0, 1, 2, 3, 4):
        log.add(0.0, status, "", status_name(status))
    messages, dropped = merge([log], level)
    assert [m.message for m in messages] == shown and dropped == []


def test_merge_orders_the_units_messages_by_their_first_time():
    a, b = UnitLog("a"), UnitLog("b")
    a.add(2.0, 1, "", "late")
    b.add(1.0, 1, "", "early")
    b.add(math.nan, 1, "", "before the start")  # a unit that never got a time: first
    assert [m.message for m in merge([a, b])[0]] == ["before the start", "early", "late"]


def test_a_unit_writing_a_new_text_every_step_cannot_fill_the_memory():
    log = UnitLog("u", max_distinct=5)
    for k in range(1000):
        log.add(float(k), 1, "", f"step {k}")
    messages, dropped = merge([log])
    assert len(messages) == 5 and log.dropped == 995
    assert dropped == [
        "u: 995 more messages of other texts were counted, not kept (the first 5 distinct ones are)"
    ]


def test_an_unknown_level_is_refused_with_the_allowed_ones():
    with pytest.raises(ValueError, match="log level 'loud': allowed debug, info, warning, error"):
        merge([UnitLog("u")], "loud")


def test_the_command_line_offers_the_modules_levels():
    assert LOG_LEVELS == LEVELS


def test_status_names():
    assert [status_name(s) for s in range(6)] == ["ok", "warning", "discard", "error", "fatal", "pending"]
    assert status_name(9) == "status 9" and status_name("Warning") == "warning"

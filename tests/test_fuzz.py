"""The short fuzz profile (CI): generated problem files and arguments for every command in the
harness's registry (tests/fuzz.py), each answered (exit 0, finite output; a solved plan's
verified final pose within the tolerance) or refused in one line (exit 2), within the time
limit, with no user file touched. The long profile is
``python bench/bench_fuzz.py``; ``--short`` reruns exactly these examples."""

import pytest

from fuzz import COMMANDS, SHORT, command_seed, examples, fuzz, os_supports_timer


@pytest.mark.skipif(not os_supports_timer(), reason="the time limit needs POSIX interval timers")
@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_generated_input_is_answered_or_refused_in_one_line(name, tmp_path):
    seed = command_seed(SHORT["seed"], name)
    n = examples(SHORT, name)
    results = fuzz(name, n, seed, tmp_path, time_limit=120.0)  # commands give up at 60 s
    bad = [r for r in results if not r.outcome.good]
    report = "\n".join(f"{r.outcome.value} ({r.fault.value}): taptraj {' '.join(r.argv)}\n  {r.detail[:300]}\n"
                       f"  problem.yaml: {' '.join(r.document.split())[:500]}" for r in bad)
    assert not bad, f"{len(bad)} of {len(results)} inputs misbehaved:\n{report}"
    assert len(results) == n


@pytest.mark.skipif(not os_supports_timer(), reason="the time limit needs POSIX interval timers")
@pytest.mark.parametrize("kind", ["computes", "waits"])
def test_the_harness_calls_a_command_that_never_ends_a_hang(kind, tmp_path, monkeypatch):
    """Its limit is CPU seconds (a command that computes for ever), with a wall backstop (one that
    waits for ever, as on a worker process): the load on the machine does not make a hang."""
    import time

    import fuzz as harness

    def forever(argv):
        while True:
            if kind == "waits":
                time.sleep(0.01)

    factor = 3.0 if kind == "waits" else 200.0  # computing, only the CPU limit can end it soon
    monkeypatch.setattr(harness, "main", forever)
    monkeypatch.setattr(harness, "WALL_FACTOR", factor)
    r = harness.run_case("tap", "not: read", [], tmp_path, time_limit=0.3)
    assert r.outcome is harness.Outcome.HANG and f"0.3 s of CPU time or {0.3 * factor:g} s of wall time" in r.detail
    assert 0.9 <= r.seconds if kind == "waits" else 0.3 <= r.seconds < 60

"""Times up front: a heavy command prints its estimated time before it starts (its decisions at a
rate measured now, over its workers), and its --help gives the time on the project's 2-core machine."""
import math

import pytest

import navmem
from navmem_lab import cli
from navmem_lab.sweeps import (
    PROBE_SECONDS_PER_DECISION,
    RUN_SECONDS_PER_DECISION,
    TEST_DECISIONS,
    SweepSpec,
    format_duration,
    help_time,
    run_decisions,
    seconds_per_decision,
    sweep_time,
)


def test_a_runs_decisions_are_its_learning_and_its_tests():
    assert run_decisions(SweepSpec("memory", iterations=1000, tests=10)) == 1000 + 10 * TEST_DECISIONS
    curve = SweepSpec("grid", (("planning_steps", (0,)),), behaviours=("cross_corridor",), budgets=(100, 400), tests=5)
    assert run_decisions(curve) == 400 + 2 * 5 * TEST_DECISIONS          # tests at every budget


def test_the_estimate_is_the_decisions_at_the_rate_over_the_workers():
    spec = SweepSpec("memory", behaviours=("curve_turn_right",), seeds=3, iterations=1000, tests=10)   # 6 runs
    seconds, line = sweep_time(spec, workers=4, per_decision=0.001)
    assert seconds == pytest.approx(math.ceil(6 / 4) * (1000 + 10 * TEST_DECISIONS) * 0.001)
    assert line == "estimated time: about 3 s (6 runs of about 1,400 decisions on 4 workers, 1.00 ms a decision measured now)"
    assert sweep_time(spec, workers=64, per_decision=0.001)[1].endswith("on 6 workers, 1.00 ms a decision measured now)")


def test_the_rate_is_measured_on_a_short_run_like_the_first():
    rate = seconds_per_decision(SweepSpec("memory", behaviours=("curve_turn_right",), seeds=1), decisions=100)
    assert 1e-6 < rate < 0.1


@pytest.mark.parametrize("seconds, said", [(0.2, "about 1 s"), (40, "about 40 s"), (400, "about 7 min"),
                                           (4000, "about 67 min"), (7200, "about 2.0 h")])
def test_durations_read_as_a_person_says_them(seconds, said):
    assert format_duration(seconds) == said


def test_help_gives_the_time_on_the_two_core_machine(capsys):
    spec = SweepSpec("memory", seeds=2)
    assert help_time(spec) == format_duration(math.ceil(len(spec.runs()) / 2) * run_decisions(spec)
                                              * RUN_SECONDS_PER_DECISION) + \
        f" on the project's 2-core machine ({len(spec.runs())} runs)"
    for command in ("ablate", "sweep", "curves"):
        with pytest.raises(SystemExit):
            cli.main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "on the project's 2-core machine" in text and "prints its own estimate before it starts" in text, command


def test_ablate_prints_its_estimate_before_the_first_run(capsys):
    assert cli.main(["ablate", "memory", "--seeds", "1", "--iterations", "60", "--tests", "1",
                     "--behaviours", "curve_turn_right", "--workers", "0"]) == 0
    err = capsys.readouterr().err
    assert "estimated time: about" in err and err.index("estimated time") < err.index("memory sweep 1/2")


def test_reproduces_estimate_is_its_measured_run_over_the_workers_at_the_rate_now(monkeypatch, capsys):
    """reproduce_time: the one-process seconds plus the worker-seconds over the workers (one a core at
    most), scaled by the rate measured now against the one when REPRODUCE_SECONDS were measured; the
    command prints it first, and --help gives the 2-core machine's time for both budgets."""
    from navmem_lab import experiments
    real = experiments.REPRODUCE_SECONDS                     # measured: every figure filled in
    assert set(real) == {"full", "quick"} and all(a > 0 and w > 0 for a, w in real.values()) \
        and PROBE_SECONDS_PER_DECISION > 0
    monkeypatch.setattr(experiments, "REPRODUCE_SECONDS", {"full": (40.0, 300.0), "quick": (3.0, 10.0)})
    monkeypatch.setattr(experiments, "default_workers", lambda: 2)
    probe = PROBE_SECONDS_PER_DECISION
    assert experiments.reproduce_time(False, 2, probe)[0] == pytest.approx(40 + 300 / 2)
    assert experiments.reproduce_time(False, 1, probe)[0] == pytest.approx(40 + 300)
    assert experiments.reproduce_time(False, 8, probe)[0] == pytest.approx(40 + 300 / 2)    # 2 cores
    assert experiments.reproduce_time(True, 2, 2 * probe)[0] == pytest.approx(2 * (3 + 10 / 2))
    assert experiments.reproduce_time(True, 1, probe)[1].startswith("estimated time: about 13 s (quick budgets on 1 "
                                                                   "worker, ")
    with pytest.raises(navmem.NavmemError, match="workers"):
        experiments.reproduce_time(False, 0, probe)
    with pytest.raises(SystemExit):
        cli.main(["reproduce", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "Time on the project's 2-core machine: about" in text and "prints its own estimate" in text


def test_demo_trains_after_its_estimate_of_the_decisions_and_its_image_module(capsys):
    """train_robot_time: the image module's seconds, a decision's seconds times the behaviours' learning
    and keep_best tests, and the task's, scaled by the rate now; --help gives the 2-core machine's."""
    from navmem_lab import demos
    pim, per, task = demos.TRAIN_ROBOT_SECONDS
    probe = PROBE_SECONDS_PER_DECISION
    assert demos.train_robot_time(1000, 0, 15, probe)[0] == pytest.approx(pim + per * 15_000 + task)
    assert demos.train_robot_time(10_000, 20, 2, 2 * probe)[0] == pytest.approx(
        2 * (pim + per * 2 * (10_000 + 20 * 10 * TEST_DECISIONS) + task))
    said = format_duration(pim + per * 15_000 + task)
    assert demos.train_robot_time(1000, 0, 15, probe)[1].startswith(f"estimated time: {said} (15 behaviours")
    with pytest.raises(SystemExit):
        cli.main(["demo", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert f"({said} on the project's 2-core machine with the defaults" in text and "prints its own estimate" in text


def test_localisations_estimate_is_its_phases_per_map_and_seed(capsys):
    """localisation_time: per map and seed, the trajectory tasks (training and a third each for
    validation and test) or the entry views' image module, the fit, and the tasks, at the rate now;
    --help gives the 2-core machine's time with the defaults."""
    from navmem_lab import localisation
    trajectory, fit, task, entry = localisation.LOCALISATION_SECONDS
    probe = PROBE_SECONDS_PER_DECISION
    assert all(v > 0 for v in localisation.LOCALISATION_SECONDS)
    one = (600 + 2 * 200) * trajectory + fit + (2 * 30 + 100) * task
    assert localisation.localisation_time(2, 3, per_decision=probe)[0] == pytest.approx(6 * one)
    assert localisation.localisation_time(1, 1, 10, 5, 300, per_decision=2 * probe)[0] == pytest.approx(
        2 * ((300 + 2 * 100) * trajectory + fit + 25 * task))
    assert localisation.localisation_time(1, 2, 30, 100, views="entry", per_decision=probe)[0] == pytest.approx(
        2 * (entry + 160 * task))
    with pytest.raises(SystemExit):
        cli.main(["localisation", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert f"with the defaults: {format_duration(6 * one)}; the command prints its own estimate" in text

"""navmem_lab.cli: the `navmem` command line, one small function per command.

`navmem maps | behaviours | reproduce | ablate | sweep | curves | render | demo | bench | pim |
show | aliasing | play`: each _cmd_* function reads its arguments and calls the lab or navmem. Errors a user
can make end with one line on stderr (``navmem: error: ...``) and exit status 1; Ctrl-C with
``navmem: interrupted`` and 130. The console script `navmem` and `python -m navmem_lab` run main().

Uses from navmem.py: NavmemError and check_range (0), load_map and bundled_maps (1), World (2),
the image module's settings (4), the behaviour registry (7), BehaviourLearner,
BehaviourSettings, scenarios and PIMPerception (8); and every module of the lab.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from navmem import (
    LAYER2_INPUTS,
    BehaviourLearner,
    BehaviourSettings,
    NavmemError,
    RegionSettings,
    World,
    __version__,
    behaviour_registry,
    bundled_maps,
    check_range,
    load_map,
)
from navmem_lab.benchmarks import (
    SOAK_CHECKS,
    bench_pim,
    bench_report,
    bench_sweep,
    format_bench,
    format_bench_sweep,
    format_pim_bench,
    format_soak,
    soak,
)
from navmem_lab.curves import CURVE_BUDGETS, LEARNING_EXPERIMENTS, learning_curves, learning_spec, upper_level_curves
from navmem_lab.demos import demo, train_robot_time
from navmem_lab.diagnostics import aliasing, dyna_steps, format_aliasing, format_upper_aliasing, upper_aliasing
from navmem_lab.experiments import (
    QUICK_NOTE,
    REPRODUCE_SECONDS,
    evaluate_pim,
    format_pim_evaluation,
    reproduce,
)
from navmem_lab.manual import play
from navmem_lab.model_files import (
    PIM_FORMAT,
    atomic_write,
    bundled_robot,
    check_writable,
    load_pim,
    load_robot,
    refuse_other_kind,
    save_pim,
)
from navmem_lab.plots import (
    close_figures,
    plot_aliasing,
    plot_codebooks,
    plot_confusion,
    plot_q_tables,
    plot_sweep,
    plot_trace,
    plot_view,
    plot_view_classes,
)
from navmem_lab.progress import Progress, progress_bar
from navmem_lab.sweeps import (
    PROBE_SECONDS_PER_DECISION,
    RUN_SECONDS_PER_DECISION,
    SWEEP_EXPERIMENTS,
    SWEEP_METRICS,
    SWEEP_VIEWS,
    SweepSpec,
    check_scheduler,
    check_sweep_output,
    format_duration,
    format_sweep_table,
    help_time,
    parse_sweep_setting,
    run_decisions,
    seconds_per_decision,
    sweep,
    sweep_time,
)
from navmem_lab.training import PIMDataSettings, train_pim


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line, and a description or epilog may be a function, called
    only when the help is shown (the times in --help read the behaviours, which --version must not)."""

    def format_help(self):
        for name in ("description", "epilog"):
            if callable(getattr(self, name)):
                setattr(self, name, getattr(self, name)())
        return super().format_help()

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _add_maps(sub) -> None:
    """The arguments of `navmem maps`."""
    sub.add_parser("maps", help="list the bundled maps", description="List the bundled maps "
                   "with their region counts.", epilog="example: navmem maps")


def _add_behaviours(sub) -> None:
    """The arguments of `navmem behaviours`."""
    sub.add_parser("behaviours", help="list the behaviour plugins found, and from where",
                   description="List the behaviours the coordinator finds: navmem's own (behaviours/) "
                   "and those installed packages register under the entry-point group navmem.behaviours. "
                   "Plugins that fail to load or break the contract are reported by module.",
                   epilog="example: navmem behaviours")


def _reproduce_help_time(quick: bool) -> str:
    """What --help says reproduce takes on the project's 2-core machine, with its 2 default workers."""
    alone, work = REPRODUCE_SECONDS["quick" if quick else "full"]
    return format_duration(alone + work / 2)


def _add_reproduce(sub) -> None:
    """The arguments of `navmem reproduce`."""
    q = sub.add_parser("reproduce", help="the paper's experiments: image module, 15 behaviours, figures, navigation",
                       description="Train the image module, learn and test the fifteen behaviours, draw the "
                       "paper's Figures 4-8, learn and test navigation tasks, and write report.md. Time on the "
                       f"project's 2-core machine: {_reproduce_help_time(False)} (--quick: "
                       f"{_reproduce_help_time(True)}); the command prints its own estimate before it starts.",
                       epilog="example: navmem reproduce -o results --quick")
    q.add_argument("-o", "--output", default="navmem-results", help="folder to write into (default: ./navmem-results)")
    q.add_argument("--quick", action="store_true", help="small budgets (seconds, not minutes)")
    q.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    q.add_argument("--cameras", action="store_true", help="behaviours learn seeing through the cameras too (slower)")
    q.add_argument("--workers", type=int, default=None,
                   help="processes the behaviours learn in (default: one per core; 1: all in this one)")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _add_ablate(sub) -> None:
    """The arguments of `navmem ablate`: a front end over `navmem sweep memory|dyna`."""
    q = sub.add_parser("ablate", help="memory on/off, Dyna on/off, over several seeds (a sweep)",
                       description="Measure the paper's claims through `navmem sweep`: memory runs the "
                       "crossing behaviours that use the turned angle on the paper's map (`navmem behaviours` "
                       "lists them; no plugin is read to build this help) with 8 "
                       "arcs and with 1 (no memory) and shows their test success; dyna runs cross_corridor and "
                       "curve_turn_right with 5 planning steps and with none (plain Q-learning) and shows the "
                       "activations until five successes in a row (learned_after: a secondary measure, gated by "
                       "exploration; `navmem curves dyna` measures learning speed by greedy learning curves). "
                       "Every run is one row of the sweep: local worker processes, a count with an ETA, -o FILE to "
                       "keep the rows and resume; the table is the sweep's (mean over seeds, 95% interval: a "
                       "bootstrap over seeds for success, inside [0, 1]; Student's t for counts). Under "
                       "DEFAULT_REWARDS, through the oracle view.",
                       epilog=lambda: "example: navmem ablate memory --seeds 5 --behaviours curve_turn_right "
                       "--workers 2. Time with the defaults: memory " + help_time(SweepSpec("memory")) + ", dyna "
                       + help_time(SweepSpec("dyna")) + "; it grows with --seeds and --iterations, and the "
                       "command prints its own estimate before it starts.")
    q.add_argument("kind", choices=["memory", "dyna"], help="which claim")
    q.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default: 5)")
    q.add_argument("--iterations", type=int, default=10_000, help="decisions of learning (default: 10000)")
    q.add_argument("--tests", type=int, default=40, help="test activations a run (default: 40)")
    q.add_argument("--behaviours", nargs="+", metavar="NAME", help="only these behaviours")
    q.add_argument("-o", "--output", metavar="FILE", help="rows to this .csv or .jsonl file, as they arrive; "
                   "an existing file of the same ablation is resumed")
    q.add_argument("--workers", type=int, help="local worker processes (default: one a core; 0: in this process)")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _add_curves(sub) -> None:
    """The arguments of `navmem curves`."""
    q = sub.add_parser("curves", help="learning curves over 20 seeds: Dyna, prioritised sweeping, step sizes, "
                       "the random phase; a report with intervals and band plots",
                       description=lambda: "Measure how fast behaviours learn: greedy test success (exploration "
                       "off, fresh "
                       "scenarios) after " + ", ".join(f"{b:,}" for b in CURVE_BUDGETS) + " decisions, over many "
                       "seeds, for each learning experiment: " + "; ".join(f"{k}: {v[0]}" for k, v in
                                                                        LEARNING_EXPERIMENTS.items())
                       + ". Each experiment's rows go to DIR/NAME.jsonl as they arrive (run again to resume); "
                       "DIR/report.md gives the mean curves with 95% bootstrap intervals over seeds, the AUC, "
                       "the decisions to 90% and every setting's effect against plain Q-learning, with "
                       "DIR/curves_NAME.png. Heavy: the experiments at 20 seeds are about 800 runs, "
                       + _curves_help_time() + "; the command prints its own estimate before it starts.",
                       epilog="example: navmem curves dyna prioritized -o learning --workers 2")
    q.add_argument("experiments", nargs="*", choices=[[]] + list(LEARNING_EXPERIMENTS), metavar="EXPERIMENT",
                   help="which (default: all): " + ", ".join(LEARNING_EXPERIMENTS))
    q.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for the rows, report and plots")
    q.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 of every setting (default: 20)")
    q.add_argument("--tests", type=int, default=20, help="test scenarios at every budget (default: 20)")
    q.add_argument("--budgets", metavar="N,N,...", help="decisions at which to test (default: "
                   + ",".join(map(str, CURVE_BUDGETS)) + ")")
    q.add_argument("--view", choices=list(SWEEP_VIEWS), default="oracle",
                   help="; ".join(f"{k}: {v}" for k, v in SWEEP_VIEWS.items()))
    q.add_argument("--workers", type=int, help="local worker processes (default: one a core; 0: in this process)")
    q.add_argument("--report-only", action="store_true", help="run nothing: write the report from the rows "
                   "already in DIR (settings with fewer seeds show their n)")
    q.add_argument("--upper", type=int, metavar="TASKS", help="instead, the upper level learning over TASKS "
                   "navigation tasks from scratch (only the target's reward), beside TASKS/5 with the a priori "
                   "routes and with random choices, the map's bundled robot's tables: DIR/upper.md and "
                   "DIR/upper.png (DIR/upper-MAP.* on another map than paper)")
    q.add_argument("--map", help="with --upper: the map, which needs a bundled robot "
                   "(paper, maze) (default: paper)")
    q.add_argument("--region-frames", type=int, metavar="N", help="with --upper: decisions in the next region "
                   "before an activation counts it left (CoordinatorSettings.region_frames; default 4); the "
                   "report is then DIR/upper[-MAP]-framesN.md")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _add_sweep(sub) -> None:
    """The arguments of `navmem sweep`."""
    q = sub.add_parser("sweep", help="an experiment over many seeds in parallel, rows to a CSV or JSON Lines file",
                       description="Run an experiment over many seeds in parallel: the memory or dyna ablation "
                       "(one row per behaviour, variant and seed) or a grid of settings. Runs go to local "
                       "processes, or with --scheduler to a Dask cluster. Each row is written the moment its run "
                       "ends; run the same command again to resume an interrupted sweep. Prints the mean and 95% "
                       "interval over seeds of every setting.",
                       epilog=lambda: "example: navmem sweep grid --set alpha=0.3,0.45,0.6 --set arcs=1,8 "
                       "--seeds 5 -o grid.csv --plot grid.png. Time: memory with the defaults "
                       + help_time(SweepSpec("memory")) + "; a run of 10,000 decisions takes about "
                       f"{round(11_600 * RUN_SECONDS_PER_DECISION)} s a worker there. The command prints "
                       "its own estimate before it starts.")
    q.add_argument("experiment", choices=list(SWEEP_EXPERIMENTS),
                   help="; ".join(f"{k}: {v}" for k, v in SWEEP_EXPERIMENTS.items()))
    q.add_argument("--set", action="append", default=[], dest="grid", metavar="FIELD=V1,V2",
                   help="vary a LearningSettings or BehaviourSettings field (repeat for a grid), e.g. alpha=0.3,0.6")
    q.add_argument("--behaviours", nargs="+", metavar="NAME", help="only these behaviours (default: the experiment's)")
    q.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 of every setting (default: 5)")
    q.add_argument("--iterations", type=int, default=10_000, help="decisions of learning a run (default: 10000)")
    q.add_argument("--tests", type=int, default=40, help="test activations a run (default: 40)")
    q.add_argument("--map", default="paper", help="bundled map name or map file (default: paper)")
    q.add_argument("--budgets", metavar="N,N,...", help="learning curves: test after each of these numbers of "
                   "decisions (columns success_N; learns up to the last, instead of --iterations)")
    q.add_argument("--keep", type=int, default=0, help="keep_best's validation scenarios: the row also gives the "
                   "kept table's success beside the final one's (default: 0, none)")
    q.add_argument("--view", choices=list(SWEEP_VIEWS), default="oracle",
                   help="; ".join(f"{k}: {v}" for k, v in SWEEP_VIEWS.items()))
    q.add_argument("-o", "--output", metavar="FILE", help="rows to this .csv or .jsonl file, as they arrive; "
                   "an existing file of the same sweep is resumed")
    where = q.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: one a core; 0: in this process)")
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="run on this Dask cluster instead (optional extra: pip install 'navmem[dask]')")
    q.add_argument("--metric", choices=list(SWEEP_METRICS), help="what the table and plot show (default: success; "
                   "learned_after for dyna)")
    q.add_argument("--plot", metavar="PNG", help="also draw the mean and 95%% interval of every setting here")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _add_render(sub) -> None:
    """The arguments of `navmem render`."""
    q = sub.add_parser("render", help="draw the map, the robot and what its cameras see",
                       description="Draw the top view (robot, field of view, region labels) beside the "
                       "two camera images, their 10x10 reductions and the depth per column.",
                       epilog="example: navmem render --map paper --pose 4.5 4.5 90 -o view.png")
    q.add_argument("--map", default="paper", help="bundled map name or map file (default: paper)")
    q.add_argument("--pose", nargs=3, type=float, metavar=("X", "Y", "THETA"), required=True,
                   help="position [m] and heading [degrees, counter-clockwise from east]")
    q.add_argument("-o", "--output", required=True, help="PNG file to write")


def _add_demo(sub) -> None:
    """The arguments of `navmem demo`."""
    q = sub.add_parser("demo", help="a trained robot on a whole navigation task, as a GIF and a PNG",
                       description="A trained robot (navmem's bundled one, or one trained quickly) navigates "
                       "from a region to a target through the cameras; written as an animated GIF (top view, "
                       "both cameras, the belief over places shaded on the map, true and believed region, class of "
                       "region seen, class of view, contact, turned angle, "
                       "behaviour and reward) and a summary PNG.",
                       epilog="example: navmem demo -o navmem-demo   (navmem demo --train --iterations 10000 "
                       "--keep-best 20 --save-robot models/paper-robot.npz makes the bundled robot again)")
    q.add_argument("--map", default="paper", help="bundled map name or map file (default: paper)")
    q.add_argument("-o", "--output", default="navmem-demo", help="folder to write into (default: ./navmem-demo)")
    q.add_argument("--seed", type=int, default=0, help="random seed of the task (and of the training) (default: 0)")
    q.add_argument("--start", help="region to start in (default: one end of the map's longest route)")
    q.add_argument("--target", help="region to reach (default: the other end)")
    q.add_argument("--steps", type=int, default=3000, help="most physics steps of 0.1 s (default: 3000)")
    at = lambda *budget: format_duration(train_robot_time(*budget, per_decision=PROBE_SECONDS_PER_DECISION)[0])
    q.add_argument("--train", action="store_true",
                   help=f"train a robot quickly, even if one is bundled ({at(1000)} on the project's 2-core "
                   f"machine with the defaults, {at(10_000, 20)} with --iterations 10000 --keep-best 20; it "
                   "prints its own estimate)")
    q.add_argument("--iterations", type=int, default=1000,
                   help="decisions of learning a behaviour when training (default: 1000)")
    q.add_argument("--keep-best", type=int, default=0, metavar="N",
                   help="when training, keep each behaviour's table that did best in N validation tests "
                   "after every 1000 decisions (default: 0, the last table)")
    q.add_argument("--robot", metavar="FILE", help="a robot file to use instead of the bundled one")
    q.add_argument("--save-robot", metavar="FILE", help="also write the robot to this .npz file")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _add_show(sub) -> None:
    """The arguments of `navmem show`."""
    q = sub.add_parser("show", help="look inside the learners: Q-tables, codebooks, classes of view, Dyna updates",
                       description="Pictures of what navmem learned: behaviours' Q-tables as heatmaps, the "
                       "image module's LVQ codebooks and its classes of view, and which cells Dyna updates.",
                       epilog="example: navmem show qtables results/tables -o qtables.png")
    show = q.add_subparsers(dest="show_command", metavar="WHAT", parser_class=_Parser)
    show.required = True
    s = show.add_parser("qtables", help="Q-tables as heatmaps, one per behaviour",
                        description="Heatmaps of behaviours' Q-tables: states down, actions across.",
                        epilog="example: navmem show qtables results/tables -o qtables.png")
    s.add_argument("learners", nargs="+", metavar="FILE_OR_DIR",
                   help="learner files (.npz from navmem reproduce's tables/ folder) or folders of them")
    s.add_argument("--all-states", action="store_true", help="every state, not only the visited ones")
    s.add_argument("-o", "--output", default="qtables.png", help="PNG file to write (default: qtables.png)")
    s = show.add_parser("codebooks", help="the Region Classifier's LVQ codebooks as image grids",
                        description="The first-layer LVQ2 codebooks of an image module, as 10x10 images.",
                        epilog="example: navmem show codebooks pim.npz -o codebooks.png")
    s.add_argument("model", help=".npz model file written by `navmem pim train`")
    s.add_argument("-o", "--output", default="codebooks.png", help="PNG file to write (default: codebooks.png)")
    s = show.add_parser("views", help="the classes of view over heading and wall distance",
                        description="Where each class of view of an image module falls: heading against "
                        "distance from the walls, in a region of each kind.",
                        epilog="example: navmem show views pim.npz -o views.png")
    s.add_argument("model", help=".npz model file written by `navmem pim train`")
    s.add_argument("-o", "--output", default="views.png", help="PNG file to write (default: views.png)")
    s = show.add_parser("trace", help="which Q-table cells the Dyna updates touch",
                        description="Learn a behaviour for a few decisions with every Q update traced, and draw "
                        "which cells a Dyna step touched (the real update and its planning updates).",
                        epilog="example: navmem show trace curve_turn_right --iterations 300 -o trace.png")
    s.add_argument("behaviour", help="behaviour name (see navmem behaviours)")
    s.add_argument("--map", default="paper", help="bundled map name or map file (default: paper)")
    s.add_argument("--iterations", type=int, default=300, help="decisions of learning (default: 300)")
    s.add_argument("--step", type=int, default=-1, help="which Dyna step to show, from 1 (default: the last)")
    s.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    s.add_argument("-o", "--output", default="trace.png", help="PNG file to write (default: trace.png)")


def _add_aliasing(sub) -> None:
    """The arguments of `navmem aliasing`."""
    q = sub.add_parser("aliasing", help="which situations need memory, on a map",
                       description="Drive a pilot through every scenario of every behaviour, group the poses "
                       "by what the behaviour perceives (class of view, class of contact), and measure how "
                       "often a percept stands for situations that need different actions, without and with "
                       "the turned angle: a verdict with numbers, and a plot.",
                       epilog="example: navmem aliasing --map paper -o aliasing.png")
    q.add_argument("--map", help="bundled map name or map file (default: paper; with --upper every bundled map)")
    q.add_argument("--arcs", type=int,                   # None: not given (refused with --upper)
                   help=f"arcs of 360 degrees for the turned angle (default: {BehaviourSettings.arcs}; "
                   "not with --upper)")
    q.add_argument("--behaviours", nargs="+", metavar="NAME", help="only these behaviours (not with --upper)")
    q.add_argument("--upper", action="store_true",
                   help="the upper level instead, for every bundled map (or --map given), without and with a "
                   "compass: from each start (region, side entered by), the region crossings until the place is "
                   "certain with perfect percepts (knowing the truth; the best policy not knowing it, worst case "
                   "and expected), the expected crossings until it stops certain at a target, and the starts no "
                   "percepts and moves can tell apart (they need a landmark)")
    q.add_argument("-o", "--output", help="also draw the plot into this PNG file (with --upper: also write the "
                   "text printed into this text file, e.g. upper.txt)")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _add_upper(sub) -> None:
    """The arguments of `navmem upper`."""
    q = sub.add_parser("upper", help="the upper level's memory, measured: belief, memoryless and compass",
                       description="The map's bundled robot (or --robot) as it ships, its class of region from "
                       "its own Region Classifier: the same TASKS tasks a seed, drawn uniformly over starts and "
                       "targets, for the belief over places (no compass: the paper's robot), a memoryless upper "
                       "level and the belief with a compass, from unknown starts; the belief from known starts "
                       "and with perfect percepts. Success, false arrivals, time-outs, activations, crossings "
                       "until certain, each with its 95% interval. About 10 minutes for 3 x 100 tasks on a "
                       "2-core machine.", epilog="example: navmem upper --seeds 3 --tasks 100 -o upper.md")
    q.add_argument("--map", default="paper", help="a bundled map with a bundled robot (default: paper)")
    q.add_argument("--robot", metavar="FILE", help="a robot file (default: the map's bundled one)")
    q.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 (default: 3)")
    q.add_argument("--tasks", type=int, default=100, help="tasks per seed (default: 100)")
    q.add_argument("--view", choices=("cameras", "truth"), default="cameras",
                   help="the class of view from the cameras (default) or from the true depth (faster)")
    q.add_argument("-o", "--output", help="also write the tables to this Markdown file")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _localisation_help_time() -> str:
    """What --help says localisation takes on the project's 2-core machine with its defaults."""
    from navmem_lab.localisation import localisation_time
    return format_duration(localisation_time(per_decision=PROBE_SECONDS_PER_DECISION)[0])


def _add_localisation(sub) -> None:
    """The arguments of `navmem localisation`."""
    q = sub.add_parser("localisation", help="where am I? navigation and self-localisation figures over seeds",
                       description="The bundled robot (or --robot) on the alike paper map and the painted one: "
                       "per seed, a Region Classifier trained with that seed (on frames along the robot's own "
                       "trajectories, or on entry views: --views) and measured on held-out ones beside the 1-NN "
                       "baseline; navigation from known and unknown starts; and localisation "
                       "tasks (far targets): crossings until the belief is certain and right, against the map's "
                       "own minimum. Prints a Markdown table per map (mean and range over seeds; pooled with "
                       "Wilson intervals). Time on the project's 2-core machine with the defaults: "
                       f"{_localisation_help_time()}; the command prints its own estimate before it starts.",
                       epilog="example: navmem localisation --seeds 5 --tasks 30 --localise 100 -o localisation.md")
    q.add_argument("--robot", metavar="FILE", help="a robot file (default: the bundled one)")
    q.add_argument("--maps", nargs="+", default=["paper", "paper-painted"], help="maps (default: paper paper-painted)")
    q.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 (default: 3)")
    q.add_argument("--tasks", type=int, default=30, help="navigation tasks per start kind and seed (default: 30)")
    q.add_argument("--localise", type=int, default=100, help="localisation tasks per seed (default: 100)")
    q.add_argument("--views", choices=("trajectory", "entry"), default="trajectory",
                   help="what the Region Classifier learns from: frames on the robot's own trajectories "
                   "(default) or views sampled on entering a region")
    q.add_argument("--trajectory-tasks", type=int,
                   help="navigation tasks whose frames it learns from (default: 600; a third as many each "
                   "for validation and test; only with --views trajectory)")
    q.add_argument("-o", "--output", help="also write the tables to this Markdown file")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _add_play(sub) -> None:
    """The arguments of `navmem play`."""
    q = sub.add_parser("play", help="drive the robot with the keyboard, in a window",
                       description="Drive the robot by hand in a matplotlib window: the map from above beside "
                       "both cameras, and what the robot senses. Keys: arrows or w/a/s/d (forward, spin left, "
                       "back, spin right), q/e curve left/right, r a new random pose, escape quits. Needs a "
                       "display.", epilog="example: navmem play --map paper --target 16")
    q.add_argument("--map", default="paper", help="bundled map name or map file (default: paper)")
    q.add_argument("--pose", nargs=3, type=float, metavar=("X", "Y", "THETA"),
                   help="start pose: position [m] and heading [degrees] (default: a random free pose)")
    q.add_argument("--target", help="a region to reach (the status line says when it is reached)")
    q.add_argument("--repeat", type=int, default=4, help="physics steps of 0.1 s a key press (default: 4)")
    q.add_argument("--seed", type=int, default=0, help="random seed of the start pose (default: 0)")


def _add_bench(sub) -> None:
    """The arguments of `navmem bench`."""
    q = sub.add_parser("bench", help="measure physics and stereo steps per second; --soak: a long checked run",
                       description="Steps per second of a physics step alone and of a full stereo step "
                       "(two 100x100 renders, reduced to 10x10, RGB split), median of several runs; robot-steps/s "
                       "against the number of robots stepped at once (B = 1, 4, 16, "
                       "64, 256), physics alone and rendered, and 64 far from every wall; what the parts of a "
                       "stereo step that cannot be skipped cost (its floor); the vector env beside SyncVectorEnv; "
                       "the block matching's two paths; the image module's stereo pairs/s; each beside the plain path "
                       "or the bound it is measured against, as a ratio. "
                       "With --soak: a million physics steps and a hundred thousand rendered steps of random "
                       "actions, checking at every step that no pose is NaN and the robot is never inside a wall, "
                       "and that memory stays flat; exits 1 if a check fails. With --sweep: runs/minute of a "
                       "small sweep with 1 and 2 local worker processes, and the speed-up.",
                       epilog="example: navmem bench --repeats 5; navmem bench --soak; navmem bench --sweep")
    q.add_argument("--map", default="paper", help="bundled map name or map file (default: paper)")
    q.add_argument("--repeats", type=int, help="runs to take the median of (default: 5; with --sweep, 1)")
    q.add_argument("--soak", action="store_true", help="the long checked run instead of the rates")
    q.add_argument("--steps", type=int, default=1_000_000, help="with --soak: physics steps (default: 1000000)")
    q.add_argument("--rendered", type=int, default=100_000, help="with --soak: rendered steps (default: 100000)")
    q.add_argument("--seed", type=int, default=0, help="with --soak: random seed of the actions (default: 0)")
    q.add_argument("--sweep", action="store_true", help="instead, runs/minute of a small sweep with 1 and 2 "
                   "local worker processes, and the speed-up")
    q.add_argument("--belief", type=int, metavar="SIZE", help="instead, one step of the belief over places on a "
                   "random SIZE x SIZE alike maze (e.g. 48), beside the dense matrix it does without")
    q.add_argument("--quiet", action="store_true", help="print no progress")


def _add_pim(sub) -> None:
    """The arguments of `navmem pim`."""
    q = sub.add_parser("pim", help="train, evaluate and time the Processing Image Module",
                       description="The Processing Image Module: an LVQ2 Region Classifier and a Kohonen VQ "
                       "View Classifier over a stereo distance profile.",
                       epilog="example: navmem pim train --map paper -o pim.npz && navmem pim eval pim.npz")
    pim = q.add_subparsers(dest="pim_command", metavar="SUBCOMMAND", parser_class=_Parser)
    pim.required = True
    t = pim.add_parser("train", help="render labelled views of a map and train the module on them",
                       epilog="example: navmem pim train --map paper -o pim.npz")
    e = pim.add_parser("eval", help="held-out accuracy of a trained module and of the 1-NN baseline",
                       epilog="example: navmem pim eval pim.npz --plots pim-plots")
    b = pim.add_parser("bench", help="time the training and the classification rates [stereo pairs/s]",
                       epilog="example: navmem pim bench --map paper")
    for a in (t, b):
        a.add_argument("--map", default="paper", help="bundled map name or map file (default: paper)")
        a.add_argument("--seed", type=int, default=0,
                       help="random seed of the training views and of the training (default: 0)")
        a.add_argument("--per-region", type=int, default=PIMDataSettings.per_region,
                       help=f"training views per region (default: {PIMDataSettings.per_region})")
    b.add_argument("--pairs", type=int, default=1000, help="stereo pairs to classify (default: 1000)")
    t.add_argument("--layer2", choices=LAYER2_INPUTS, default=RegionSettings.layer2_input,
                   help="what layer 2 reads: class distances (default) or the paper's winner coordinates")
    t.add_argument("-o", "--output", required=True, help=".npz model file to write")
    e.add_argument("model", help=".npz model file written by `navmem pim train`")
    e.add_argument("--seed", type=int, default=None, help="seed of the held-out views (default: the training seed + 1)")
    e.add_argument("--per-region", type=int, default=None, help="held-out views per region (default: 40)")
    e.add_argument("--plots", metavar="DIR", help="also write codebooks.png, confusion.png and view-classes.png here")
    for a in (t, e, b):
        a.add_argument("--quiet", action="store_true", help="print no progress")


def _build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="navmem", description="Navigation with memory in a partially observable "
                "environment: maps, a differential-drive robot with stereo cameras, an image module, "
                "behaviours that learn with a turned-angle memory, and their coordinator.",
                epilog="example: navmem render --map paper --pose 4.5 4.5 90 -o view.png")
    p.add_argument("--version", action="version", version=f"navmem {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for add in (_add_maps, _add_behaviours, _add_reproduce, _add_ablate, _add_sweep, _add_curves, _add_render,
                _add_demo, _add_show, _add_aliasing, _add_localisation, _add_upper, _add_bench, _add_pim, _add_play):
        add(sub)
    return p


def _cmd_maps(args) -> int:
    for name, path in bundled_maps().items():
        m = load_map(path)
        kinds = ", ".join(f"{n} {k.replace('_', '-')}" for k, n in m.count().items() if n)
        print(f"{name:8s} {len(m.regions):3d} regions ({kinds})  {m.cols}x{m.rows} tiles")
    return 0


def _cmd_behaviours(args) -> int:
    registry = behaviour_registry()
    for b in registry:
        way = "at sight" if b.at_sight else "blind"
        entry = "" if b.entry == "any" else f" ({b.entry.replace('_', ' ')})"
        print(f"{b.name:30s} {'/'.join(b.region_kinds):10s} {way:9s} exit {b.exit:9s}{entry:14s} {b.origin}")
    for module, message in registry.problems:
        print(f"navmem: broken behaviour plugin {module}: {message}", file=sys.stderr)
    print(f"{len(registry)} behaviours" + (f", {len(registry.problems)} broken plugins" if registry.problems else ""))
    return 0


def _cmd_reproduce(args) -> int:
    check_range("reproduce", "seed", args.seed, 0, None, integer=True)
    say = Progress(args.quiet)
    info = reproduce(args.output, quick=args.quick, seed=args.seed, cameras=args.cameras, progress=say,
                     workers=args.workers)
    mine, worker = info["peak_mb"]
    print(f"wrote {info['report'].resolve()} and {len(info['figures'])} figures in {info['seconds']:.0f} s (peak "
          f"memory {mine:.0f} MB" + (f", the largest worker {worker:.0f} MB)" if worker else ")"))
    if args.quick:
        print(f"note: {QUICK_NOTE}")
    return 0


def _cmd_ablate(args) -> int:
    registry = behaviour_registry()
    for name in args.behaviours or ():              # every name before any learning: a typo costs nothing
        b = registry[name]
        if args.kind == "memory" and "class_of_turned_angle" not in b.inputs:
            raise NavmemError(f"behaviour {name} does not use the turned angle: the memory ablation cannot "
                              "change it; choose among " + ", ".join(
                                  x.name for x in registry if "class_of_turned_angle" in x.inputs))
    check_range("ablate", "seeds", args.seeds, 1, 100_000, integer=True)
    check_range("ablate", "iterations", args.iterations, 1, None, integer=True)
    spec = SweepSpec(args.kind, behaviours=tuple(args.behaviours or ()), seeds=args.seeds,
                     iterations=args.iterations, tests=args.tests)
    if args.output:
        check_sweep_output(args.output)
    say = Progress(args.quiet)
    say(sweep_time(spec, args.workers)[1])
    result = sweep(spec, args.output, workers=args.workers, progress=say)
    print(f"reward set {spec.reward_set}; learned and tested through {SWEEP_VIEWS[spec.view]}")
    print(format_sweep_table(result))
    print(f"{len(result.rows)} runs ({result.resumed} resumed, {result.ran} run on {result.where}) in "
          f"{result.seconds:.1f} s" + (f"; rows in {Path(args.output).resolve()}" if args.output else ""))
    return 0


def _budgets(text: str | None) -> tuple:
    """--budgets 250,1000,4000 as a tuple of decisions (empty when not given)."""
    if not text:
        return ()
    try:
        return tuple(int(b) for b in text.split(","))
    except ValueError:
        raise NavmemError(f"--budgets {text}: give whole numbers of decisions, e.g. 250,1000,4000") from None


def _given(args, *dests) -> list:
    """The flags of the options ``dests`` (argparse dest names) given on the command line (not None)."""
    return [f"--{d.replace('_', '-')}" for d in dests if getattr(args, d) is not None]


def _cmd_curves(args) -> int:
    budgets = _budgets(args.budgets) or CURVE_BUDGETS
    say = Progress(args.quiet)
    if args.upper is not None:
        frames = args.region_frames
        m = load_map(args.map or "paper")
        command = f"navmem curves --upper {args.upper}" + ("" if m.name == "paper" else f" --map {m.name}") \
            + ("" if frames is None else f" --region-frames {frames}") + f" -o {args.output}"
        path = upper_level_curves(args.upper, args.output, m, frames, say, command)
        print(f"wrote {path.resolve()}")
        return 0
    given = _given(args, "map", "region_frames")
    if given:
        verb = "goes" if len(given) == 1 else "go"
        raise NavmemError(f"{' and '.join(given)} only {verb} with --upper "
                          "(the behaviours' curves are on the paper map)")
    names = list(dict.fromkeys(args.experiments or LEARNING_EXPERIMENTS))
    command = "navmem curves " + " ".join(names) + f" -o {args.output} --seeds {args.seeds} --tests {args.tests}" \
        + (f" --budgets {args.budgets}" if args.budgets else "") + (f" --view {args.view}" if args.view != "oracle"
                                                                   else "")
    if not args.report_only:
        say(_curves_time(names, args, budgets))
    report, results = learning_curves(args.output, names, args.seeds, args.tests, budgets, args.view, args.workers,
                                      args.report_only, say, command)
    print(f"wrote {report.resolve()} and {len(results)} plots ({sum(len(r.rows) for r in results.values())} runs)")
    return 0


def _curves_specs(names, seeds=20, tests=20, budgets=CURVE_BUDGETS, view="oracle") -> list:
    """The sweeps `navmem curves` runs (the views experiment: through the oracle and the classifier)."""
    return [learning_spec(n, seeds=seeds, tests=tests, budgets=budgets, view=v)
            for n in names for v in (("oracle", "classifier") if n == "views" else (view,))]


def _curves_help_time() -> str:
    specs = _curves_specs(list(LEARNING_EXPERIMENTS))
    seconds = sum(math.ceil(len(s.runs()) / 2) * run_decisions(s) * RUN_SECONDS_PER_DECISION for s in specs)
    return f"{format_duration(seconds)} on the project's 2-core machine for all of them"


def _curves_time(names, args, budgets) -> str:
    """The estimate `navmem curves` prints before it starts: its sweeps' decisions at a rate measured now
    (on the first of them; a run through the classifier is slower)."""
    specs = _curves_specs(names, args.seeds, args.tests, budgets, args.view)
    rate = seconds_per_decision(specs[0])
    seconds = sum(sweep_time(s, args.workers, rate)[0] for s in specs)
    runs = sum(len(s.runs()) for s in specs)
    return f"estimated time: {format_duration(seconds)} ({runs} runs, {1e3 * rate:.2f} ms a decision measured now)"


def _cmd_sweep(args) -> int:
    grid = [parse_sweep_setting(text) for text in args.grid]
    spec = SweepSpec(args.experiment, grid, behaviours=tuple(args.behaviours or ()), seeds=args.seeds,
                     iterations=args.iterations, tests=args.tests, map=args.map, budgets=_budgets(args.budgets),
                     keep=args.keep, view=args.view)
    if args.output:
        check_sweep_output(args.output)
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    plot = Path(args.plot) if args.plot else None
    if plot is not None:                         # say so now, not after the sweep
        if plot.suffix.lower() != ".png":
            raise NavmemError(f"--plot {args.plot}: the plot must be a .png file")
        if not plot.parent.is_dir():
            raise NavmemError(f"cannot write {plot}: the folder {plot.parent} does not exist")
    say = Progress(args.quiet)
    if args.scheduler is None:                   # a cluster's speed is not this machine's
        say(sweep_time(spec, args.workers)[1])
    result = sweep(spec, args.output, workers=args.workers, scheduler=args.scheduler, progress=say)
    print(f"reward set {spec.reward_set}; learned and tested through {SWEEP_VIEWS[spec.view]}")
    print(format_sweep_table(result, args.metric))
    told = [f"{result.resumed} found in {args.output}"] if result.resumed else []
    told += [f"{result.ran} run on {result.where}"] if result.ran else []
    told += ["a truncated last line dropped and run again"] if result.dropped else []
    print(f"{len(result.rows)} runs ({'; '.join(told)}) in {result.seconds:.1f} s"
          + (f"; rows in {Path(args.output).resolve()}" if args.output else ""))
    if plot is not None:
        print(f"wrote {plot_sweep(result, plot, args.metric).resolve()}")
    return 0


def _pose_of(option) -> tuple:
    """--pose X Y THETA, THETA in degrees, as (x, y, theta [rad]); a heading beyond a full turn is
    refused, and one that looks like radians (1.57, not a whole number of degrees) gets a note."""
    x, y, theta = option
    if abs(theta) > 360:
        raise NavmemError(f"--pose {x:g} {y:g} {theta:g}: THETA is in degrees, -360 to 360")
    if 0 < abs(theta) <= 2 * math.pi and not float(theta).is_integer():
        print(f"note: --pose THETA is in degrees: {theta:g} is {theta:g} degrees; "
              f"{theta:g} rad would be {math.degrees(theta):.0f}", file=sys.stderr)
    return x, y, math.radians(theta)


def _cmd_render(args) -> int:
    world = World(args.map, pose=_pose_of(args.pose))
    out = Path(args.output)
    if out.suffix.lower() != ".png":
        raise NavmemError(f"-o {args.output}: the output must be a .png file")
    atomic_write(out, lambda f: plot_view(world).savefig(f, format="png", dpi=110))
    close_figures()
    print(f"wrote {out.resolve()}")
    return 0


def _cmd_demo(args) -> int:
    check_range("demo", "steps", args.steps, 1, None, integer=True)
    check_range("demo", "seed", args.seed, 0, None, integer=True)
    check_range("demo", "iterations", args.iterations, 1, None, integer=True)
    for name in ("robot", "save_robot"):
        if getattr(args, name) and Path(getattr(args, name)).suffix != ".npz":
            raise NavmemError(f"--{name.replace('_', '-')} {getattr(args, name)}: a robot file must end in .npz")
    info = demo(args.output, args.map, seed=args.seed, iterations=args.iterations, start=args.start,
                target=args.target, max_steps=args.steps, train=args.train, robot=args.robot,
                save_to=args.save_robot, keep_best=args.keep_best, progress=Progress(args.quiet))
    verdict = "reached" if info["reached"] else "did not reach"
    print(f"a robot {info['robot']} {verdict} region {info['target']} from {info['start']} in {info['steps']} "
          f"steps through regions {' > '.join(info['regions'])} ({info['contacts']} decisions touching a wall)")
    print(f"wrote {info['gif'].resolve()} ({info['frames']} frames)")
    print(f"wrote {info['png'].resolve()}")
    return 0


def _cmd_play(args) -> int:
    pose = None if args.pose is None else _pose_of(args.pose)
    control = play(args.map, pose=pose, target=args.target, repeat=args.repeat, seed=args.seed)
    print(f"drove {control.steps} steps" + (f"; reached region {control.target}" if control.reached else ""))
    return 0


def _png_output(name: str) -> Path:
    """The -o of a command that draws: a .png file in a folder that exists (checked before any work)."""
    out = Path(name)
    if out.suffix.lower() != ".png":
        raise NavmemError(f"-o {name}: the output must be a .png file")
    return check_writable(out)


def _cmd_show(args) -> int:
    out = _png_output(args.output)
    if args.show_command == "qtables":
        plot_q_tables(args.learners, out, states="all" if args.all_states else "visited")
    elif args.show_command == "codebooks":
        plot_codebooks(load_pim(args.model), out)
    elif args.show_command == "views":
        plot_view_classes(load_pim(args.model), path=out)
    else:
        check_range("show trace", "iterations", args.iterations, 1, 100_000, integer=True)
        learner = BehaviourLearner(args.map, behaviour_registry()[args.behaviour], seed=args.seed)
        trace = []
        learner.learn(args.iterations, trace=trace)
        step = args.step - 1 if args.step > 0 else args.step
        plot_trace(trace, out, step=step, inputs=learner.behaviour.inputs)
        steps = dyna_steps(trace)
        print(f"{len(steps)} Dyna steps: {len(steps)} real and {len(trace) - len(steps)} planning updates "
              f"of {learner.behaviour.name}'s table")
    close_figures()
    print(f"wrote {out.resolve()}")
    return 0


def _cmd_aliasing(args) -> int:
    if args.upper:
        # Each map's upper-level aliasing, printed and with -o also written as text (atomically; a .png is
        # refused: the upper level draws no plot). --arcs and --behaviours belong to the lower level: refused.
        given = _given(args, "arcs", "behaviours")
        if given:
            raise NavmemError(f"{' and '.join(given)} cannot go with --upper (the upper level has no arcs nor "
                              "behaviours)")
        out = check_writable(args.output) if args.output else None
        if out is not None and out.suffix.lower() == ".png":
            raise NavmemError(f"-o {args.output}: with --upper there is no plot; -o writes the text (e.g. upper.txt)")
        text = "".join(format_upper_aliasing(upper_aliasing(name)) + "\n"
                       for name in ([args.map] if args.map else list(bundled_maps())))
        _print_report(text, out, end="")
        return 0
    out = _png_output(args.output) if args.output else None
    arcs = BehaviourSettings.arcs if args.arcs is None else args.arcs
    r = aliasing(args.map or "paper", arcs=arcs, behaviours=args.behaviours,
                 progress=Progress(args.quiet))
    print(format_aliasing(r))
    if out is not None:
        plot_aliasing(r, out)
        close_figures()
        print(f"wrote {out.resolve()}")
    return 0


def _print_report(text: str, out, end: str = "\n") -> None:
    """Print a report, and write it (atomically) to ``out`` too when one was given."""
    print(text, end=end)
    if out is not None:
        atomic_write(out, lambda f: f.write(text.encode()))
        print(f"wrote {out.resolve()}")


def _cmd_localisation(args) -> int:
    from navmem_lab.localisation import format_localisation_figures, localisation_figures, localisation_inputs
    check_range("localisation", "seeds", args.seeds, 1, 1000, integer=True)
    # tasks, localise and every map before the robot is loaded
    maps, seeds = localisation_inputs("localisation", args.maps, range(args.seeds), args.tasks, args.localise)
    out = check_writable(args.output) if args.output else None
    path = args.robot or bundled_robot("paper")
    if path is None:
        raise NavmemError("no bundled robot: give one with --robot (navmem demo --train --save-robot FILE makes one)")
    say = Progress(args.quiet)
    if args.trajectory_tasks is not None and args.views == "entry":
        raise NavmemError("--trajectory-tasks only goes with --views trajectory (entry views are sampled, not driven)")
    trajectory_tasks = 600 if args.trajectory_tasks is None else args.trajectory_tasks
    check_range("localisation", "trajectory_tasks", trajectory_tasks, 3, 100_000, integer=True)
    figures = localisation_figures(load_robot(path), maps, tuple(seeds), args.tasks, args.localise, progress=say,
                                   views=args.views, trajectory_tasks=trajectory_tasks)
    _print_report(format_localisation_figures(figures), out)
    return 0


def _cmd_upper(args) -> int:
    from navmem_lab.localisation import format_upper_level_figures, upper_level_figures
    m = load_map(args.map)
    check_range("upper", "seeds", args.seeds, 1, 1000, integer=True)
    check_range("upper", "tasks", args.tasks, 1, 100_000, integer=True)
    out = check_writable(args.output) if args.output else None
    path = args.robot or bundled_robot(m.name)
    if path is None:
        raise NavmemError(f"no bundled robot for map {m.name!r}: give one with --robot")
    say = Progress(args.quiet)
    figures = upper_level_figures(load_robot(path, m), m, tuple(range(args.seeds)), args.tasks, args.view, say)
    _print_report(format_upper_level_figures(figures), out)
    return 0


def _cmd_soak(args) -> int:
    r = soak(args.map, args.steps, args.rendered, args.seed, progress=Progress(args.quiet))
    print(format_soak(r))
    if not r["ok"]:
        raise NavmemError("soak failed: " + "; ".join(SOAK_CHECKS[c] for c, n in r["failures"].items() if n))
    return 0


def _cmd_bench(args) -> int:
    if args.soak:
        return _cmd_soak(args)
    repeats = args.repeats if args.repeats is not None else (1 if args.sweep else 5)
    check_range("bench", "repeats", repeats, 1, 100, integer=True)
    if args.sweep:
        r = bench_sweep(repeats=repeats, progress=Progress(args.quiet))
        print(format_bench_sweep(r))
        return 0
    if args.belief is not None:
        from navmem_lab.localisation import bench_belief, format_bench_belief
        check_range("bench", "belief", args.belief, 2, 100, integer=True)
        print(format_bench_belief(bench_belief(args.belief)))
        return 0
    print(format_bench(bench_report(args.map, repeats, Progress(args.quiet))))
    return 0


def _cmd_pim(args) -> int:
    say = Progress(args.quiet)
    if args.pim_command == "train":
        out = refuse_other_kind(args.output, PIM_FORMAT)   # say so now, not after the training
        data = PIMDataSettings(per_region=args.per_region)
        with progress_bar(say, 0, "training views", "view") as bar:
            pim = train_pim(args.map, args.seed, data, RegionSettings(layer2_input=args.layer2), progress=say,
                            count=bar.count)
        save_pim(out, pim)
        print(f"trained on {len(pim.baseline[1])} entry views of map {pim.map.name!r} in "
              f"{pim.timings['data'] + pim.timings['fit']:.1f} s; wrote {out.resolve()}")
    elif args.pim_command == "eval":
        pim = load_pim(args.model)
        if args.plots and not Path(args.plots).is_dir():
            Path(args.plots).mkdir(parents=True)
        r = evaluate_pim(pim, args.seed, args.per_region, progress=say)
        print(format_pim_evaluation(r, pim))
        if args.plots:
            for name, draw in (("codebooks", lambda p: plot_codebooks(pim, p)),
                               ("confusion", lambda p: plot_confusion(r, p)),
                               ("view-classes", lambda p: plot_view_classes(pim, path=p))):
                print(f"wrote {draw(Path(args.plots) / f'{name}.png').resolve()}")
    else:
        r = bench_pim(args.map, args.seed, args.per_region, args.pairs, progress=say)
        print(format_pim_bench(r))
    return 0


_COMMANDS = {"maps": _cmd_maps, "behaviours": _cmd_behaviours, "reproduce": _cmd_reproduce, "ablate": _cmd_ablate,
             "sweep": _cmd_sweep, "render": _cmd_render, "demo": _cmd_demo, "bench": _cmd_bench, "pim": _cmd_pim,
             "show": _cmd_show, "aliasing": _cmd_aliasing, "localisation": _cmd_localisation, "upper": _cmd_upper,
             "play": _cmd_play, "curves": _cmd_curves}


def _kept(args, started: float) -> tuple:
    """After a Ctrl-C: (what the interrupted command kept, whether running it again resumes)."""
    if args.command == "reproduce":
        out = Path(args.output)
        tables = sorted((out / "tables").glob("*.npz")) if out.is_dir() else []
        kept = [f"the image module of map {name} ({out / file})" for name, file in
                (("paper", "pim.npz"), ("paper-painted", "pim-paper-painted.npz")) if (out / file).is_file()]
        if tables:
            kept.append(f"{len(tables)} behaviours' checkpoints in {out / 'tables'} (each as of its last "
                        "thousand decisions)")
        if (out / "memory.jsonl").is_file() and (out / "memory.jsonl").stat().st_size:
            kept.append(f"the memory ablation's runs finished so far ({out / 'memory.jsonl'})")
        if kept:
            return ", ".join(kept[:-1]) + (" and " if len(kept) > 1 else "") + kept[-1], True
    elif args.command == "sweep":
        if args.output and Path(args.output).is_file():
            return f"the runs finished so far, in {args.output}", True
        if not args.output:
            return "nothing (give -o FILE to keep each run's row as it ends, and resume)", False
    elif args.command == "demo" and args.save_robot:
        saved = Path(args.save_robot)
        if saved.is_file() and saved.stat().st_mtime >= started:
            return f"the robot, in {saved} (give --robot {saved} instead of --train)", False
    elif args.command == "ablate":
        if args.output and Path(args.output).is_file():
            return f"the runs finished so far, in {args.output}", True
        return "nothing (give -o FILE to keep each run's row as it ends, and resume)", False
    elif args.command == "curves" and args.upper is None and Path(args.output).is_dir():
        return f"the runs finished so far, in {args.output}/*.jsonl", True
    return "nothing", False


def _command_line(argv) -> str:
    """The command as the user typed it, to run again."""
    import shlex
    return "navmem " + shlex.join(sys.argv[1:] if argv is None else [str(a) for a in argv])


def _interrupted(args, argv, started: float) -> int:
    """Ctrl-C: one line saying what was kept and the command that resumes (or runs it again)."""
    bars = sys.modules.get("tqdm")
    for bar in list(getattr(getattr(bars, "tqdm", None), "_instances", ()) or ()):
        bar.close()                                 # the bar's line ends before ours
    kept, resumes = _kept(args, started)
    again = "to resume, run" if resumes else "to run it again"
    print(f"navmem: interrupted; kept {kept}; {again}: {_command_line(argv)}", file=sys.stderr, flush=True)
    return 130


def main(argv: Sequence[str] | None = None) -> int:
    """The ``navmem`` command line; returns the exit status."""
    try:
        args = _build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("navmem: interrupted while starting; nothing was done", file=sys.stderr, flush=True)
        return 130
    started = time.time()
    try:
        return _COMMANDS[args.command](args)
    except (NavmemError, OSError) as err:
        msg = str(err) if isinstance(err, NavmemError) else f"{err.strerror or err}: {err.filename or ''}"
        print(f"navmem: error: {msg}".rstrip(": "), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return _interrupted(args, argv, started)

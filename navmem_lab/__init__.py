"""navmem_lab: what is built on top of navmem.py, the paper's system.

navmem.py is the paper; this package stands beside it, one module per job:

    training ..... the labelled views the image module learns from, and train_pim
    experiments .. reproduce (the paper's Figures 4-8 and its report), ablations,
                   the image module's evaluation and its 1-NN baseline
    sweeps ....... runs over seeds and settings, local processes or a Dask cluster,
                   their tables and intervals
    curves ....... learning curves over seeds: their intervals, AUC, effects against a
                   baseline, the learning report
    stats ........ the intervals: Student's t, the bootstrap, Wilson (and the normal quantile)
    diagnostics .. aliasing (which situations need memory; which starts need a landmark; the exact yardstick),
                   looking inside learners
    localisation . where am I: navigation and self-localisation figures over seeds
    plots ........ Q-tables, Dyna traces, activations, codebooks, confusion, sweeps;
                   the map from above (top_view) and the notebook pictures
    demos ........ the trained robot (train it) and the demo
    model_files .. every model file: the image module, a behaviour's table and its
                   checkpoints, the trained robot; writing any file safely
    variants ..... the experiment variants (OLVQ1, LVQ2.1, LVQ3, the inverse-time rate,
                   prioritised sweeping, the step size by visits), registered in navmem's
                   variants seam when the lab is imported
    batched ...... many robots stepped at once (Robots) and many poses rendered at once
                   (render_many), for the vector env
    benchmarks ... speed figures, and the soak test
    progress ..... what long runs tell while they run: lines, and tqdm bars with an ETA
    manual ....... drive the robot with the keyboard (`navmem play`)
    envs ......... the Gymnasium environment (optional extra "gym") and its percept wrappers
    cli .......... the `navmem` command line
    starting ..... a Ctrl-C to the command while the lab still imports: one line

Every public name of those modules is here too, so a REPL needs one import more than
navmem's own::

    >>> import navmem, navmem_lab as lab
    >>> lab.reproduce("out", quick=True)
    >>> pim = lab.train_pim("paper", seed=0)
    >>> cross = navmem.behaviour_registry()["cross_corridor"]
    >>> lab.plot_q_tables(navmem.train_behaviour("paper", cross, 1000))

NavMemEnv, its wrappers, NavMemVectorEnv, register_envs and gym_env_id come from navmem_lab.envs.
When gymnasium is installed, ``import navmem_lab`` imports that module, which registers the ids
(navmem/Paper-v0, ...), so that ``gymnasium.make`` finds them whichever of the two was imported
first, and ``gymnasium.make("navmem_lab:navmem/Paper-v0")`` works in any process. Without
gymnasium, ``import navmem_lab`` works all the same, and the names say how to get it on first use.
"""

import importlib.util

import navmem_lab.starting  # noqa: F401  (before anything slow: the command's Ctrl-C while starting)
import navmem_lab.variants  # noqa: F401  (first: the variants are registered before any module reads a setting)
from navmem import NavmemError
from navmem_lab.batched import (
    OPEN_REACH,
    Robots,
    RobotSteps,
    contact_classes,
    fine_clearance,
    halving_paths,
    open_radii,
    render_many,
)
from navmem_lab.benchmarks import (
    SOAK_CHECKS,
    bench,
    bench_batch,
    bench_batch_clear,
    bench_env,
    bench_fast_paths,
    bench_floor,
    bench_pim,
    bench_report,
    bench_sweep,
    bench_vector_env,
    format_bench,
    format_bench_sweep,
    format_pim_bench,
    format_soak,
    pillow_reduce,
    soak,
    soak_problem,
)
from navmem_lab.cli import main
from navmem_lab.curves import (
    CURVE_BUDGETS,
    LEARNING_EXPERIMENTS,
    LEVEL,
    UPPER_CONDITIONS,
    VIEW_EXPERIMENTS,
    curve_auc,
    curve_effects,
    curve_table,
    decisions_to,
    format_curve_table,
    format_effects,
    format_upper,
    learning_curves,
    learning_report,
    learning_spec,
    perception_text,
    upper_level_curve,
    upper_level_curves,
    upper_level_report,
)
from navmem_lab.demos import (
    HOLD_LAST_FRAME,
    TRAIN_ROBOT_SECONDS,
    demo,
    pilot_action,
    route_pilot,
    train_robot,
    train_robot_time,
    walk,
)
from navmem_lab.diagnostics import (
    AMBIGUOUS_SHARE,
    MEMORY_GAIN,
    AliasingRow,
    aliasing,
    arrival_yardstick,
    drivable_moves,
    dyna_steps,
    format_aliasing,
    format_upper_aliasing,
    indistinguishable,
    localisation_crossings,
    localisation_yardstick,
    map_minimum,
    percept_mixing,
    upper_aliasing,
    view_class_map,
    wall_distance,
)
from navmem_lab.experiments import (
    QUICK_NOTE,
    REPRODUCE_SECONDS,
    ablation,
    check_reproduce_output,
    evaluate_pim,
    format_pim_evaluation,
    nearest_neighbour_regions,
    reproduce,
    reproduce_time,
)
from navmem_lab.localisation import (
    LOCALISATION_SECONDS,
    TRAJECTORY_REGION,
    UPPER_VARIANTS,
    VIEW_SOURCES,
    alike_maze,
    bench_belief,
    draw_tasks,
    format_bench_belief,
    format_localisation_figures,
    format_upper_level_figures,
    frame_votes,
    localisation_figures,
    localisation_inputs,
    localisation_tasks,
    localisation_time,
    navigation_tasks,
    paired_difference,
    run_tasks,
    summarise_tasks,
    summarise_upper,
    trajectory_frames,
    trajectory_region_classifier,
    upper_level_figures,
    with_region_classifier,
    with_trajectory_classifier,
)
from navmem_lab.manual import PLAY_KEYS, ManualControl, interactive_backend, play, robot_frame
from navmem_lab.model_files import (
    ADDED_LATER,
    LEARNER_ARRAYS,
    LEARNER_FORMAT,
    LEARNER_META,
    LEARNER_VERSION,
    MAP_META,
    MAX_MEMBER_BYTES,
    MAX_META_DEPTH,
    MAX_NUMBER,
    MODEL_FORMATS,
    OUTCOMES,
    PIM_ARRAYS,
    PIM_FORMAT,
    PIM_META,
    PIM_VERSION,
    REGION_SOURCES,
    ROBOT_ARRAYS,
    ROBOT_BEHAVIOUR_META,
    ROBOT_FORMAT,
    ROBOT_META,
    ROBOT_VERSION,
    Want,
    atomic_write,
    bundled_robot,
    check_array,
    check_fields,
    check_writable,
    load_learner,
    load_pim,
    load_robot,
    map_text,
    read_meta,
    read_model_file,
    refuse_other_kind,
    remove_stale_temporaries,
    save_learner,
    save_pim,
    save_robot,
    train_with_checkpoint,
)
from navmem_lab.plots import (
    BEHAVIOUR_COLOURS,
    PAPER_WINDOW,
    add_notebook_pictures,
    behaviour_colour,
    belief_image,
    close_figures,
    plot_activations,
    plot_aliasing,
    plot_belief_steps,
    plot_codebooks,
    plot_confusion,
    plot_curves,
    plot_paper_figures,
    plot_q_tables,
    plot_sweep,
    plot_trace,
    plot_upper,
    plot_view,
    plot_view_classes,
    running_mean,
    state_label,
    top_view,
)
from navmem_lab.progress import Progress, progress_bar
from navmem_lab.stats import (
    bootstrap_interval,
    confusion_matrix,
    mean_interval,
    student_t_cdf,
    student_t_quantile,
    wilson_interval,
)
from navmem_lab.sweeps import (
    PROBE_SECONDS_PER_DECISION,
    RUN_SECONDS_PER_DECISION,
    SCHEDULER_PROTOCOLS,
    SWEEP_EXPERIMENTS,
    SWEEP_FORMATS,
    SWEEP_INTERVALS,
    SWEEP_METRICS,
    SWEEP_TIMING,
    SWEEP_VIEWS,
    TEST_DECISIONS,
    SweepResult,
    SweepSpec,
    check_scheduler,
    check_sweep_output,
    dask_executor,
    default_workers,
    format_duration,
    format_sweep_table,
    help_time,
    learned_after,
    local_executor,
    metric_value,
    parse_sweep_setting,
    probe_rate,
    run_calls,
    run_decisions,
    saved_rows,
    scaled_estimate,
    seconds_per_decision,
    sweep,
    sweep_fields,
    sweep_run,
    sweep_table,
    sweep_time,
)
from navmem_lab.training import (
    HEADING_MODES,
    VIEW_SPLITS,
    PIMDataSettings,
    TrainedPIM,
    ViewData,
    add_sensor_noise,
    border_distance,
    check_trained,
    make_entry_views,
    make_view_data,
    make_views_at,
    train_pim,
    views_rng,
)
from navmem_lab.variants import (
    PrioritizedSweeping,
    expected_target,
    inverse_time_rate,
    inverse_time_schedule,
    lvq3_update,
    lvq21_update,
    olvq1_steps,
    olvq1_update,
    prioritized_sweeping,
    sweep_priority,
    visit_step_size,
)

_ENVS = ("NavMemEnv", "PerceptObservation", "DiscreteObservation", "NavMemVectorEnv", "register_envs", "gym_env_id")

__all__ = [
    # training
    "HEADING_MODES", "VIEW_SPLITS", "PIMDataSettings", "ViewData", "border_distance", "add_sensor_noise",
    "make_view_data", "make_entry_views", "make_views_at", "views_rng", "TrainedPIM", "check_trained",
    "train_pim",
    # experiments
    "reproduce", "QUICK_NOTE", "reproduce_time", "REPRODUCE_SECONDS", "check_reproduce_output",
    "ablation", "evaluate_pim", "format_pim_evaluation",
    "nearest_neighbour_regions",
    # sweeps
    "SWEEP_EXPERIMENTS", "SWEEP_METRICS", "SWEEP_FORMATS", "SWEEP_TIMING", "parse_sweep_setting", "SweepSpec",
    "sweep_run", "learned_after", "local_executor", "dask_executor", "SweepResult", "sweep",
    "sweep_table", "format_sweep_table", "RUN_SECONDS_PER_DECISION", "TEST_DECISIONS", "run_decisions",
    "seconds_per_decision", "probe_rate", "scaled_estimate", "PROBE_SECONDS_PER_DECISION",
    "sweep_time", "format_duration", "help_time", "SWEEP_VIEWS", "SWEEP_INTERVALS",
    "sweep_fields", "metric_value", "SCHEDULER_PROTOCOLS", "check_scheduler",
    "check_sweep_output", "default_workers", "run_calls", "saved_rows",
    # stats
    "student_t_cdf", "student_t_quantile", "mean_interval", "bootstrap_interval",
    "wilson_interval", "confusion_matrix",
    # curves
    "CURVE_BUDGETS", "LEVEL", "curve_auc", "decisions_to", "curve_table",
    "curve_effects", "format_curve_table", "format_effects", "learning_report", "learning_curves",
    "LEARNING_EXPERIMENTS", "VIEW_EXPERIMENTS", "learning_spec",
    "UPPER_CONDITIONS", "upper_level_curve", "upper_level_curves", "perception_text", "format_upper",
    "upper_level_report",
    # diagnostics
    "aliasing", "AliasingRow", "percept_mixing", "AMBIGUOUS_SHARE", "MEMORY_GAIN", "dyna_steps",
    "view_class_map", "wall_distance", "upper_aliasing", "indistinguishable", "localisation_crossings",
    "format_aliasing", "format_upper_aliasing", "drivable_moves",
    "localisation_yardstick", "map_minimum", "arrival_yardstick",
    # localisation
    "navigation_tasks", "localisation_tasks", "summarise_tasks", "with_region_classifier",
    "localisation_figures", "localisation_time", "LOCALISATION_SECONDS",
    "localisation_inputs", "format_localisation_figures", "trajectory_frames",
    "frame_votes", "TRAJECTORY_REGION", "trajectory_region_classifier", "VIEW_SOURCES",
    "with_trajectory_classifier", "UPPER_VARIANTS", "draw_tasks", "run_tasks", "summarise_upper",
    "paired_difference", "upper_level_figures", "format_upper_level_figures", "alike_maze", "bench_belief",
    "format_bench_belief",
    # plots
    "BEHAVIOUR_COLOURS", "behaviour_colour", "running_mean", "PAPER_WINDOW", "plot_activations", "plot_paper_figures",
    "plot_q_tables", "state_label", "plot_trace", "plot_codebooks", "plot_confusion",
    "plot_view_classes", "plot_sweep", "plot_curves", "plot_upper", "plot_aliasing", "plot_view", "belief_image",
    "plot_belief_steps", "add_notebook_pictures", "close_figures", "top_view",
    # demo
    "train_robot", "train_robot_time", "TRAIN_ROBOT_SECONDS", "demo", "HOLD_LAST_FRAME",
    "route_pilot", "pilot_action", "walk",
    # model files
    "check_writable", "atomic_write", "PIM_FORMAT", "PIM_VERSION", "LEARNER_FORMAT", "LEARNER_VERSION",
    "ROBOT_FORMAT", "ROBOT_VERSION", "MODEL_FORMATS", "refuse_other_kind", "map_text", "read_model_file",
    "MAX_MEMBER_BYTES", "MAX_META_DEPTH", "MAX_NUMBER", "Want", "MAP_META", "PIM_META", "LEARNER_META",
    "ROBOT_BEHAVIOUR_META", "ROBOT_META", "ADDED_LATER", "read_meta", "check_fields", "check_array", "PIM_ARRAYS",
    "LEARNER_ARRAYS", "OUTCOMES", "REGION_SOURCES", "ROBOT_ARRAYS", "remove_stale_temporaries",
    "save_pim", "load_pim", "save_learner", "load_learner", "train_with_checkpoint", "save_robot", "load_robot",
    "bundled_robot",
    # variants
    "olvq1_update", "lvq21_update", "lvq3_update", "inverse_time_rate", "olvq1_steps", "inverse_time_schedule",
    "visit_step_size", "expected_target", "sweep_priority", "PrioritizedSweeping", "prioritized_sweeping",
    # batched
    "Robots", "RobotSteps", "contact_classes", "OPEN_REACH", "open_radii", "fine_clearance", "halving_paths",
    "render_many",
    # bench
    "bench", "bench_batch", "bench_batch_clear", "bench_env", "bench_floor", "bench_fast_paths", "bench_vector_env",
    "bench_pim", "pillow_reduce",
    "bench_sweep", "soak", "bench_report", "format_bench", "format_bench_sweep", "format_pim_bench", "format_soak",
    "soak_problem", "SOAK_CHECKS",
    # progress
    "Progress", "progress_bar",
    # manual
    "PLAY_KEYS", "ManualControl", "play", "robot_frame", "interactive_backend",
    # envs (imported on first use)
    *_ENVS,
    # cli
    "main",
]

add_notebook_pictures()     # navmem's objects get their pictures in a notebook (drawn by navmem_lab.plots)


def __getattr__(name):
    """navmem_lab.NavMemEnv and the other names of navmem_lab.envs, imported on first use (PEP 562)."""
    if name in _ENVS:
        from navmem_lab import envs
        return getattr(envs, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


if importlib.util.find_spec("gymnasium") is not None:   # gymnasium is installed: register the ids now,
    try:                                                  # whatever was imported first (a test per order)
        from navmem_lab import envs  # noqa: F401
    except NavmemError:                                   # installed but broken: navmem_lab.NavMemEnv says why
        pass

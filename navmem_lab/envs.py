"""navmem_lab.envs: navmem's robot as a Gymnasium environment (the optional extra "gym").

One ordinary class, NavMemEnv, its vector form NavMemVectorEnv (many robots at once:
``gymnasium.make_vec("navmem/Paper-v0", num_envs=64, vectorization_mode="vector_entry_point")``),
and one Gymnasium id per bundled map (navmem/Paper-v0, the alike paper map and the default;
navmem/PaperPainted-v0, its painted reading; navmem/Loop-v0, navmem/Tmaze-v0, navmem/Maze-v0), registered when
this module is imported, which ``import navmem_lab`` does whenever gymnasium is installed:

    >>> import navmem_lab, gymnasium
    >>> env = gymnasium.make("navmem/Paper-v0", memory=True)

or, without importing navmem_lab first, ``gymnasium.make("navmem_lab:navmem/Paper-v0")``.
``import navmem_lab`` never needs gymnasium: without it, this module is not imported.

Uses from navmem.py: World (2. World and robot: the pose, the physics, the contact
sensors, the cameras), wrap_angle, the actions and classes of contact (2); bundled_maps, load_map and
classes_of_region (1. Map), entry_behind (8); for the percept wrappers GroundTruthPerception (8) and
TurnedAngle (6. Memory).

PerceptObservation gives the paper's percepts (class of region, of view, of contact, of turned
angle) as a MultiDiscrete observation, and DiscreteObservation makes that one Discrete state
for a tabular learner (tutorial t11).
"""

from __future__ import annotations

import math

import numpy as np

from navmem import (
    ACTION_NAMES,
    ACTIONS,
    CONTACT_CLASSES,
    NO_CONTACT,
    CameraSettings,
    NavmemError,
    Pose,
    RobotSettings,
    World,
    bundled_maps,
    entry_behind,
    load_map,
    wrap_angle,
)
from navmem_lab.batched import Robots, contact_classes, render_many
from navmem_lab.manual import interactive_backend, robot_frame

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError:
    raise NavmemError("the Gymnasium environment needs the optional extra: "
                      "pip install 'navmem[gym]' (or pip install gymnasium)") from None


def _reset_options(options) -> dict:
    """The options of a reset, checked: start_region, start_pose and target, nothing else."""
    options = dict(options or {})
    unknown = set(options) - {"start_region", "start_pose", "target"}
    if unknown:
        raise NavmemError(f"unknown reset options {sorted(unknown)}; the options are start_region, "
                          "start_pose, target")
    return options


def _task_target(m, start: str, target, rng) -> str:
    """The label of a task's target: ``target`` if given, else a random region other than ``start``."""
    if target is None:
        others = [r.label for r in m.regions if r.label != start] or [start]
        target = others[int(rng.integers(len(others)))]
    return m.region(target).label


def _reward(touching, terminated):
    """The environment's reward (scalars or arrays): -0.01 a step, -0.1 more on a step that ends
    touching a wall, +1 on reaching the target region."""
    return -0.01 - 0.1 * touching + 1.0 * terminated


class NavMemEnv(gym.Env):
    """Drive navmem's robot to a target region, seeing what it sees.

    Description
        The robot starts at a random free pose (or one given in
        ``reset(options=...)``) and must reach the target region of the
        map. It sees through its two cameras and feels through its four
        contact sensors; where it is stays hidden (it is in ``info``).

    Action Space
        ``Discrete(6)``:

        ====  ===========  =====================================
        0     forward      both wheels 0.30 m/s
        1     curve_left   0.15 / 0.30 m/s
        2     curve_right  0.30 / 0.15 m/s
        3     spin_left    -0.15 / 0.15 m/s (6.9 degrees a step)
        4     spin_right   0.15 / -0.15 m/s
        5     back         both wheels -0.15 m/s
        ====  ===========  =====================================

    Observation Space
        ``Dict``: ``left`` and ``right`` camera images, uint8, height x
        width x 3: ``image_size`` x ``image_size``, the camera's 100x100
        images reduced by the filter of the paper's 10x10
        (StereoCameras.reduce): 10 by default, any size from 10 to 100,
        such as 36, 64 or 84 for the usual CNN policies, 100 the full
        images; ``contacts``, MultiBinary(4) (front, back, left, right);
        with ``memory=True`` also ``turned_angle``, the sum of the
        rotations since the episode began, wrapped into [-pi, pi) [rad]
        (the paper bins it into arcs of 360 degrees, so no more is needed).

    Rewards
        -0.01 every step, -0.1 more on a step that ends touching a wall,
        +1 on reaching the target region.

    Termination
        Terminated when the robot is in the target region; truncated by
        the registered ``max_episode_steps`` (150 steps per region).

    Options of reset
        ``start_region`` (a label), ``start_pose`` (x [m], y [m],
        theta [rad]), ``target`` (a label); by default the start is
        random and the target a random other region.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 12}

    def __init__(self, map="paper", target=None, image_size: int = 10, memory: bool = False,
                 render_mode=None, robot: RobotSettings | None = None, camera: CameraSettings | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise NavmemError(f"render_mode {render_mode!r} is not one of "
                              + ", ".join(self.metadata["render_modes"]))
        self.world = World(map, robot=robot, camera=camera, seed=0)
        cams = self.world.cameras.settings
        if cams.width != cams.height:
            raise NavmemError("NavMemEnv needs square camera images (CameraSettings.width == height)")
        low = min(10, cams.reduced)
        if not isinstance(image_size, (int, np.integer)) or isinstance(image_size, bool) \
                or not low <= image_size <= cams.width:
            raise NavmemError(f"image_size = {image_size!r}: it must be a whole number from {low} to {cams.width}: "
                              f"{cams.reduced} (the paper's reduced images, the default), 36, 64 or 84 for the "
                              f"usual CNN policies (36 and up for Stable-Baselines3's), or {cams.width} "
                              "(the full camera images)")
        image_size = int(image_size)
        self.image_size, self.memory, self.render_mode = image_size, memory, render_mode
        self.default_target = None if target is None else self.world.map.region(target).label
        image = spaces.Box(0, 255, (image_size, image_size, 3), np.uint8)
        obs = {"left": image, "right": image, "contacts": spaces.MultiBinary(4)}
        if memory:
            obs["turned_angle"] = spaces.Box(-math.pi, math.pi, (1,), np.float32)
        self.observation_space = spaces.Dict(obs)
        self.action_space = spaces.Discrete(len(ACTIONS))
        self.target, self.turned, self.trajectory, self._figure = None, 0.0, [], None

    def _observe(self, contacts):
        view = self.world.see()
        left, right = view.left, view.right
        if self.image_size != left.shape[0]:
            left, right = self.world.cameras.reduce(np.stack([left, right]), self.image_size)
        obs = {"left": left, "right": right, "contacts": np.array(contacts, dtype=np.int8)}
        if self.memory:
            obs["turned_angle"] = np.array([wrap_angle(self.turned)], dtype=np.float32).clip(-math.pi, math.pi)
        return obs

    def _info(self):
        reg = self.world.region
        return {"pose": self.world.pose, "region": reg.label if reg else None,
                "region_kind": reg.kind if reg else None, "target": self.target,
                "class_of_contact": self.world.class_of_contact}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = _reset_options(options)
        m = self.world.map
        if "start_pose" in options:
            self.world.reset(options["start_pose"])
        else:
            self.world.reset(self.world.random_pose(options.get("start_region"), rng=self.np_random))
        self.target = _task_target(m, self.world.region.label, options.get("target", self.default_target),
                                   self.np_random)
        self.turned, self.trajectory = 0.0, [self.world.pose]
        if self.render_mode == "human":
            self.render()                              # the first picture, before any step
        return self._observe(self.world.contacts()), self._info()

    def step(self, action):
        if self.target is None:
            raise NavmemError("call reset() before step()")
        if not self.action_space.contains(action):
            raise NavmemError(f"NavMemEnv.step: action {action!r} is not in {self.action_space} "
                              f"(0 .. {len(ACTIONS) - 1}: {', '.join(ACTION_NAMES)})")
        step = self.world.step(int(action))
        self.turned += step.rotation
        self.trajectory.append(step.pose)
        reg = self.world.region
        terminated = reg is not None and reg.label == self.target
        reward = _reward(step.class_of_contact != NO_CONTACT, terminated)
        if self.render_mode == "human":
            self.render()
        return self._observe(step.contacts), reward, terminated, False, self._info()

    def render(self):
        if self.render_mode is None:
            return None
        frame = _frame(self.world, self.target, self.trajectory)
        if self.render_mode == "rgb_array":
            return frame
        self._figure = _show(self._figure, frame, self.metadata["render_fps"])
        return None

    def close(self):
        self._figure = _close(self._figure)

    def __repr__(self):
        return (f"NavMemEnv(map={self.world.map.name!r}, image_size={self.image_size}, "
                f"memory={self.memory}, target={self.target!r})")


def _frame(world: World, target, trajectory) -> np.ndarray:
    """The rgb_array frame of a robot at ``world``'s pose heading for ``target``, along ``trajectory``."""
    reg, contact = world.region, world.class_of_contact
    text = (f"region {reg.label if reg else '-'} -> target {target}   "
            f"class of contact {contact} ({CONTACT_CLASSES[contact]})")
    return np.asarray(robot_frame(world, world.see(), trajectory, text))


def _show(figure, frame: np.ndarray, fps: float):
    """Draw ``frame`` in the matplotlib window ``figure`` (None: open it); returns the window, or None
    when there is no display (said once)."""
    import matplotlib.pyplot as plt
    if not interactive_backend():
        _warn_no_display()
        return None
    if figure is None:
        figure = plt.figure("navmem")
        figure.add_subplot().imshow(frame).axes.set_axis_off()
    figure.axes[0].images[0].set_data(frame)
    plt.pause(1.0 / fps)
    return figure


def _close(figure) -> None:
    """Close a window of _show, if one is open; returns None (no window)."""
    if figure is not None:
        import matplotlib.pyplot as plt
        plt.close(figure)


_WARNED = []


def _warn_no_display() -> None:
    """Say once (a process) that human rendering shows nothing here, rather than nothing at all."""
    if not _WARNED:
        import warnings

        import matplotlib
        _WARNED.append(True)
        warnings.warn(f"NavMemEnv: render_mode='human' needs a display, and matplotlib's backend is "
                      f"{matplotlib.get_backend()!r}: nothing is shown. Use render_mode='rgb_array' for the "
                      "frames, or run where there is a display.", UserWarning, stacklevel=4)


# -- the paper's percepts as a discrete observation ---------------------------------


class PerceptObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """NavMemEnv observed as the paper's robot perceives: four classes instead of images.

    The observation is ``MultiDiscrete([len(region_classes), views, 6, arcs])``:

    ====  ======================  ===================================================
    0     class of region         index into ``region_classes``: navmem.classes_of_region
                                  of the map (what the views tell on entering a region,
                                  facing in), then ``None`` (not known: between regions,
                                  or a start whose way in is a wall)
    1     class of view           from ``perceive`` (its n_views classes)
    2     class of contact        navmem's 5..10 less 5: none, front, left, right,
                                  back, two or more (navmem.CONTACT_CLASSES)
    3     class of turned angle   the rotation since the robot entered its region,
                                  in ``arcs`` equal arcs of 360 degrees
    ====  ======================  ===================================================

    region="class" (the default) is the paper's percept: the class of region of the region the
    robot is in, entered by the side it came in by (at the start: the side behind it), as
    ``perceive.class_of_region`` tells it. On the alike paper map that names a region's shape,
    not which region it is. region="label" observes the region's label instead (the map's labels,
    then ``None``): an oracle, the place a robot that knows where it is would use.
    perceive: anything that, called with the World, gives (region label, class of view), has
    ``n_views`` and ``class_of_region(world, entry)``: by default navmem.GroundTruthPerception (the
    true class of region and 27 classes of view from the true distances; nothing to train, nothing
    rendered), or a navmem.PIMPerception to see through a trained image module (``region="pim"``:
    the Region Classifier's class of region). The region's label that ``perceive`` gives is the
    simulator's border-crossing event, as in the coordinator. The turned angle starts again at zero
    whenever the robot enters a region, as the paper's memory starts again with each behaviour,
    which is activated on entering a region. The camera images the environment renders are
    dropped; the rewards and the ending stay its own.
    """

    def __init__(self, env, perceive=None, arcs: int = 8, region: str = "class"):
        gym.utils.RecordConstructorArgs.__init__(self, perceive=perceive, arcs=arcs, region=region)
        gym.ObservationWrapper.__init__(self, env)
        from navmem import GroundTruthPerception, TurnedAngle, classes_of_region
        base = env.unwrapped
        if not isinstance(base, NavMemEnv):
            raise NavmemError(f"PerceptObservation wraps a NavMemEnv, not {type(base).__name__}")
        if region not in ("class", "label"):
            raise NavmemError(f"PerceptObservation: region must be 'class' or 'label', not {region!r}")
        self.perceive = perceive if perceive is not None else GroundTruthPerception(base.world.cameras.settings)
        self.memory = TurnedAngle(arcs)
        self.region = region
        names = classes_of_region(base.world.map) if region == "class" else tuple(base.world.map.labels)
        self.region_classes = tuple(names) + (None,)
        self._index = {name: k for k, name in enumerate(self.region_classes)}
        self.observation_space = spaces.MultiDiscrete([len(self.region_classes), int(self.perceive.n_views),
                                                       len(CONTACT_CLASSES), arcs])
        self._label, self._class, self._turned = None, None, 0.0

    def reset(self, *, seed=None, options=None):
        self._label, self._class, self._turned = None, None, 0.0
        self.memory.reset()
        return super().reset(seed=seed, options=options)

    def _class_of_region(self, world, came_from) -> object:
        """The class of region of the robot's region, entered from region ``came_from`` (None: at a start)."""
        if self.region == "label" or world.region is None:
            return world.region.label if world.region is not None else None
        entry = None if came_from is None else world.map.side_towards(world.region, came_from)
        if entry is None:                                        # a start, or a jump: the side behind the robot
            entry = entry_behind(world.region, world.pose[2], None)
        return None if entry is None else self.perceive.class_of_region(world, entry)

    def observation(self, observation):
        world = self.env.unwrapped.world
        turned = self.env.unwrapped.turned                       # the rotation since the episode began [rad]
        self.memory.update(turned - self._turned)
        self._turned = turned
        label, view = self.perceive(world)
        if label != self._label:                                 # a border crossed: the memory restarts
            if label is not None:
                self._class = self._class_of_region(world, self._label)
                self.memory.reset()
            self._label = label if label is not None else self._label
        name = self._class if label is not None else None
        return np.array([self._index.get(name, len(self.region_classes) - 1), view,
                         world.class_of_contact - NO_CONTACT, self.memory.class_of_turned_angle], dtype=np.int64)


class DiscreteObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """A MultiDiscrete observation as one Discrete state index (row-major), for a tabular learner:

    >>> env = DiscreteObservation(PerceptObservation(gymnasium.make("navmem/Loop-v0")))
    >>> q = np.zeros((env.observation_space.n, env.action_space.n))

    ``unravel(s)`` gives the parts back.
    """

    def __init__(self, env):
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        if not isinstance(env.observation_space, spaces.MultiDiscrete):
            raise NavmemError(f"DiscreteObservation needs a MultiDiscrete observation, not {env.observation_space}")
        self.sizes = tuple(int(n) for n in env.observation_space.nvec)
        self.observation_space = spaces.Discrete(int(np.prod(self.sizes)))

    def observation(self, observation):
        return int(np.ravel_multi_index(tuple(int(v) for v in observation), self.sizes))

    def unravel(self, state: int) -> tuple:
        """The parts of a state index, as PerceptObservation gives them."""
        return tuple(int(v) for v in np.unravel_index(state, self.sizes))


def gym_env_id(map_name: str) -> str:
    """The registered Gymnasium id of a bundled map: 'paper' -> 'navmem/Paper-v0',
    'paper-painted' -> 'navmem/PaperPainted-v0'."""
    return "navmem/" + "".join(part.capitalize() for part in map_name.split("-")) + "-v0"


def register_envs() -> list:
    """Register one Gymnasium id per bundled map (navmem/Paper-v0, ...); returns the ids.

    Called when this module is first imported, which ``import navmem_lab`` does whenever
    gymnasium is installed (so also ``gymnasium.make("navmem_lab:navmem/Paper-v0")``, which
    imports navmem_lab); calling it again registers nothing twice.
    """
    ids = []
    for name in bundled_maps():
        env_id = gym_env_id(name)
        if env_id not in gym.registry:
            steps = 150 * len(load_map(name).regions)          # time enough to cross the map twice
            gym.register(id=env_id, entry_point="navmem_lab.envs:NavMemEnv", kwargs={"map": name},
                         max_episode_steps=steps, vector_entry_point="navmem_lab.envs:NavMemVectorEnv")
        ids.append(env_id)
    return ids


register_envs()


# -- many robots at once: a native Gymnasium vector environment ---------------------------------

class NavMemVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` NavMemEnv at once, as one Gymnasium vector environment.

    >>> envs = gymnasium.make_vec("navmem/Paper-v0", num_envs=64, vectorization_mode="vector_entry_point")

    Step for step the same as ``SyncVectorEnv`` over ``num_envs`` single NavMemEnv
    with the registered time limit and the same seeds (an int seed s seeds sub-environment
    k with s + k), to the bit: the same observations, rewards, terminations, truncations
    and the next-step autoreset of Gymnasium's vector environments. It steps its robots with
    one Robots call (navmem_lab.batched), casts all their cameras' rays in one call
    (render_many; each pair is then composed on its own) and reduces the images
    with StereoCameras.reduce (what the whole buys: ``navmem bench``, docs/guide/speed.rst).
    ``info`` has the keys and masks SyncVectorEnv gives: ``pose`` ((num_envs, 3) floats here,
    a Pose per sub-environment there), ``region``, ``region_kind``, ``target`` (labels, None
    between regions), ``class_of_contact``, each with its ``_key`` mask (all True: every
    sub-environment gives every key). ``render_mode`` as NavMemEnv's: ``render()`` gives a tuple
    of the sub-environments' frames ("rgb_array"), each the frame SyncVectorEnv gives, or
    ("human") draws them in a grid in one window on every reset and step.
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array", "human"],
                "render_fps": 12}

    def __init__(self, num_envs: int = 1, map="paper", target=None, image_size: int = 10, memory: bool = False,
                 render_mode=None, robot: RobotSettings | None = None, camera: CameraSettings | None = None,
                 max_episode_steps: int | None = None):
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise NavmemError(f"num_envs = {num_envs!r}: it must be a whole number >= 1")
        self._single = NavMemEnv(map, target, image_size, memory, render_mode, robot=robot, camera=camera)
        self.render_mode, self._figure = render_mode, None
        self._trajectories = [[] for _ in range(num_envs)]        # kept only for render()
        self.robots = Robots(self._single.world.map, num_envs, robot, camera, seed=0)
        self.world = self.robots.world                       # random poses, the cameras
        self.num_envs, self.image_size, self.memory = num_envs, image_size, memory
        self.max_episode_steps = max_episode_steps
        self.single_observation_space = self._single.observation_space
        self.single_action_space = self._single.action_space
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.default_target = self._single.default_target
        self._rngs = [None] * num_envs
        self.targets = [None] * num_envs
        self.turned = np.zeros(num_envs)
        self.elapsed = np.zeros(num_envs, np.int64)
        self._autoreset = np.zeros(num_envs, bool)

    def _reset_one(self, k: int, seed=None, options=None) -> None:
        """Sub-environment k as NavMemEnv.reset does it (with its own seeded generator)."""
        if seed is not None or self._rngs[k] is None:
            self._rngs[k], _ = gym.utils.seeding.np_random(seed)
        rng, options = self._rngs[k], _reset_options(options)
        m = self.world.map
        pose = options["start_pose"] if "start_pose" in options else \
            self.world.random_pose(options.get("start_region"), rng=rng)
        self.robots.reset([pose], which=[k])
        self.targets[k] = _task_target(m, m.region_at(*self.robots.poses[k, :2]).label,
                                       options.get("target", self.default_target), rng)
        self.turned[k], self.elapsed[k] = 0.0, 0
        if self.render_mode is not None:
            self._trajectories[k] = [Pose(*self.robots.poses[k])]

    def _observe(self, contacts) -> dict:
        cams = self.world.cameras
        views = render_many(cams, self.robots.poses)                            # the rays in one call
        images = np.stack([np.stack([v.left, v.right]) for v in views])        # (n, 2, H, W, 3)
        if self.image_size != images.shape[2]:
            images = cams.reduce(images, self.image_size)
        obs = {"left": images[:, 0], "right": images[:, 1], "contacts": np.asarray(contacts, np.int8)}
        if self.memory:
            obs["turned_angle"] = wrap_angle(self.turned).astype(np.float32)[:, None].clip(-math.pi, math.pi)
        return obs

    def _info(self, contacts) -> dict:
        m = self.world.map
        regions = [m.region_at(x, y) for x, y in self.robots.poses[:, :2]]
        info = {"pose": self.robots.poses.copy(),
                "region": np.array([r.label if r else None for r in regions], object),
                "region_kind": np.array([r.kind if r else None for r in regions], object),
                "target": np.array(self.targets, object), "class_of_contact": contact_classes(contacts)}
        every = np.ones(self.num_envs, bool)
        return {name: value for key, v in info.items() for name, value in ((key, v), ("_" + key, every.copy()))}

    def reset(self, *, seed=None, options=None):
        seeds = [None] * self.num_envs if seed is None else \
            [seed + k for k in range(self.num_envs)] if isinstance(seed, int) else list(seed)
        if len(seeds) != self.num_envs:
            raise NavmemError(f"{len(seeds)} seeds for {self.num_envs} environments")
        for k, s in enumerate(seeds):
            self._reset_one(k, s, options)
        self._autoreset[:] = False
        contacts = self.robots.contacts()
        if self.render_mode == "human":
            self.render()
        return self._observe(contacts), self._info(contacts)

    def step(self, actions):
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,) or not np.issubdtype(actions.dtype, np.integer) \
                or actions.min() < 0 or actions.max() >= len(ACTIONS):
            raise NavmemError(f"NavMemVectorEnv.step takes ({self.num_envs},) actions 0 .. {len(ACTIONS) - 1} "
                              f"({', '.join(ACTION_NAMES)}), not {actions.dtype} of shape {actions.shape}")
        again = self._autoreset.copy()                       # ended last step: reset now, action ignored
        steps = self.robots.step(actions)
        for k in np.nonzero(again)[0]:
            self._reset_one(k)
        contacts = steps.contacts.copy()
        if again.any():
            contacts[again] = self.robots.contacts()[again]
        m = self.world.map
        live = ~again
        self.turned[live] += steps.rotation[live]
        self.elapsed[live] += 1
        regions = [m.region_at(x, y) for x, y in self.robots.poses[:, :2]]
        terminated = np.array([r is not None and r.label == t for r, t in zip(regions, self.targets)]) & live
        rewards = np.where(live, _reward(steps.class_of_contact != NO_CONTACT, terminated), 0.0)
        truncated = live & (self.elapsed >= self.max_episode_steps) if self.max_episode_steps else np.zeros_like(live)
        self._autoreset = terminated | truncated
        if self.render_mode is not None:
            for k in np.nonzero(live)[0]:
                self._trajectories[k].append(Pose(*self.robots.poses[k]))
        if self.render_mode == "human":
            self.render()
        return self._observe(contacts), rewards, terminated, truncated, self._info(contacts)

    def render(self):
        """The sub-environments' frames as SyncVectorEnv gives them ("rgb_array"), or ("human")
        all of them drawn in a grid in one window; None without a render_mode."""
        if self.render_mode is None:
            return None
        world = self._single.world                        # a World to put at each robot's pose in turn
        frames = []
        for k in range(self.num_envs):
            world.reset(self.robots.poses[k])
            frames.append(_frame(world, self.targets[k], self._trajectories[k]))
        if self.render_mode == "rgb_array":
            return tuple(frames)
        cols = math.ceil(math.sqrt(self.num_envs))             # a grid, as near square as it goes
        blank = np.full_like(frames[0], 250)
        frames += [blank] * (-len(frames) % cols)
        grid = np.concatenate([np.concatenate(frames[r:r + cols], axis=1) for r in range(0, len(frames), cols)])
        self._figure = _show(self._figure, grid, self.metadata["render_fps"])
        return None

    def close_extras(self, **kwargs):
        self._figure = _close(self._figure)

    def __repr__(self):
        return f"NavMemVectorEnv({self.num_envs} x map={self.world.map.name!r}, image_size={self.image_size})"

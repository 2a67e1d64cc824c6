"""Reproducibility: one seed, one result, in any process (fresh ones, with other string-hash seeds);
no global random generator is ever called, nor named in the sources."""
import random
import re
import subprocess
import sys

import numpy as np
import pytest
from helpers import ENV, ROOT

FINGERPRINT = r'''
import hashlib, tempfile
from pathlib import Path
import numpy as np
import navmem
import navmem_lab


def fingerprint(seed):
    """A hash of a world's random walk, a learned behaviour (its whole file) and its tests, and a PIM."""
    h = hashlib.sha256()
    world = navmem.World("loop", seed=seed)
    for a in np.random.default_rng(seed).integers(len(navmem.ACTIONS), size=300):
        h.update(repr(world.step(int(a)).pose).encode())
    learner = navmem.train_behaviour("loop", navmem.BehaviourRegistry.discover()["curve_turn_right"], 200, seed=seed)
    with tempfile.TemporaryDirectory() as folder:
        h.update(navmem_lab.save_learner(Path(folder) / "l.npz", learner).read_bytes())
    h.update(repr(learner.test(3, seed=seed)).encode())
    pim = navmem_lab.train_pim("paper", seed=seed, data=navmem_lab.PIMDataSettings(per_region=4, test_per_region=2),
                               region=navmem.RegionSettings(layer1_per_class=1, layer2_per_class=1, placement_epochs=1),
                               view=navmem.ViewSettings(n_classes=4))
    for net in pim.region.layer1 + [pim.region.layer2, pim.region.layer3]:
        h.update(net.codebook.tobytes())
    h.update(pim.view.vq.codebook.tobytes())
    return h.hexdigest()
'''
_SPACE = {}
exec(FINGERPRINT, _SPACE)
fingerprint = _SPACE["fingerprint"]


@pytest.fixture(scope="module")
def in_two_processes():
    """fingerprint(4) computed in two fresh processes at once, with different string-hash seeds."""
    procs = [subprocess.Popen([sys.executable, "-c", FINGERPRINT + "\nprint(fingerprint(4))"], text=True,
                              env=dict(ENV, PYTHONHASHSEED=str(k)), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
             for k in (1, 2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [err for _, err in outs]
    return [out.strip() for out, _ in outs]


def test_the_same_seed_gives_the_same_results_in_other_processes(in_two_processes):
    assert in_two_processes[0] == in_two_processes[1] == fingerprint(4)


def test_the_global_generators_change_nothing_and_other_seeds_differ(in_two_processes):
    random.seed(123)
    np.random.seed(123)
    random.shuffle(list(range(50)))
    np.random.shuffle(np.arange(50))
    first = fingerprint(4)
    random.seed(99999)
    np.random.seed(99999)
    np.random.random(1000)
    random.random()
    assert fingerprint(4) == first == in_two_processes[0]
    assert fingerprint(5) != first


LEGACY_NUMPY = ["seed", "random", "rand", "randn", "randint", "random_integers", "random_sample", "ranf", "sample",
                "choice", "shuffle", "permutation", "normal", "uniform", "standard_normal", "bytes", "get_state",
                "set_state", "binomial", "poisson", "exponential", "integers"]
PYTHON_RANDOM = ["random", "randint", "randrange", "choice", "choices", "shuffle", "sample", "uniform", "gauss",
                 "normalvariate", "seed", "getrandbits", "getstate", "setstate"]


def test_no_global_random_generator_is_ever_called(monkeypatch, in_two_processes):
    def forbidden(*args, **kwargs):
        raise AssertionError("navmem used a global random generator")
    for name in LEGACY_NUMPY:
        if hasattr(np.random, name):
            monkeypatch.setattr(np.random, name, forbidden)
    for name in PYTHON_RANDOM:
        monkeypatch.setattr(random, name, forbidden)
    assert fingerprint(4) == in_two_processes[0]


def test_the_sources_use_no_global_random_state():
    pattern = re.compile(r"np\.random\.(?!default_rng\b|Generator\b)\w+|numpy\.random\.(?!Generator\b)\w+\(|"
                         r"^\s*(import random\b|from random import)", re.M)
    for path in [ROOT / "navmem.py", *sorted((ROOT / "navmem_lab").glob("*.py")),
                 *sorted((ROOT / "behaviours").glob("*.py")), *sorted((ROOT / "tutorials").glob("*.py"))]:
        found = pattern.findall(path.read_text(encoding="utf-8"))
        assert not found, f"{path.name}: {found}"

"""executor_bench --sim-motions gives the executor config/sim.yaml's moves, read from the file
(not a copy of them), as parameters every reader of ``-p name:=value`` takes as numbers."""

import yaml

from touch_localizer.executor.preset import RobotPreset
from touch_sim_fr3.config import default_config_path, load_params_file
from touch_sim_fr3.ros.executor_bench import SIM_MOTION_KEYS, sim_motion


def test_the_sim_motions_are_config_sim_yamls_and_a_preset_takes_them():
    sim = load_params_file(default_config_path())
    given = dict(o.split(":=") for o in sim_motion())
    assert list(given) == list(SIM_MOTION_KEYS)
    values = {k: yaml.safe_load(v) for k, v in given.items()}
    assert values == {k: float(sim[f"motion.{k}"]) for k in SIM_MOTION_KEYS}
    motion = RobotPreset.from_values(values, "test").motion_config()
    assert {k: getattr(motion, k) for k in SIM_MOTION_KEYS} == values

"""The Gymnasium environment: check_env, a fresh interpreter, determinism, the lag law
against `tasrobot step` to the ADC's resolution."""

from __future__ import annotations

import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from controllers.digital.lag_law import LagLaw
from lab.steptest import run_step_test
from tasrobot.env import ENV_ID, Tasrobot0Env
from twin.system import Twin


def test_check_env_passes():
    """On the registered environment (with its spec, so the render and close checks run),
    and the one warning is the action space's volts (not [-1, 1])."""
    import warnings

    env = gymnasium.make(ENV_ID).unwrapped
    assert isinstance(env, Tasrobot0Env) and env.spec is not None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    said = [str(w.message) for w in caught]
    assert len(said) == 1 and "symmetric and normalized" in said[0], said


def test_make_in_a_fresh_interpreter():
    code = (
        "import gymnasium; e = gymnasium.make('tasrobot.env:tasrobot/Tasrobot0-v0'); "
        "o, i = e.reset(seed=3); print(o.shape, i['host'])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "(4,)" in out.stdout and "1987" in out.stdout
    assert ENV_ID == "tasrobot/Tasrobot0-v0"


def test_reset_with_a_seed_is_deterministic():
    env = gymnasium.make("tasrobot.env:" + ENV_ID).unwrapped
    runs = []
    for _ in range(2):
        obs, info = env.reset(seed=7)
        seq = [obs] + [env.step(np.array([0.3], dtype=np.float32))[0] for _ in range(20)]
        runs.append((np.array(seq), info["goal_v"]))
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1] == runs[1][1]


def test_the_lag_law_through_the_env_reproduces_tasrobot_step():
    """The host's lag law at the seat against the board's own loop (`tasrobot step`'s
    test): the pot codes agree to one ADC code over the step's first 1.5 s."""
    ref = np.array(run_step_test(Twin(), joint="body", volts=5.0, duration_s=1.5).pot_v)
    env = Tasrobot0Env(joints=("body",))
    obs, _ = env.reset(seed=0, options={"goal_v": [5.0]})
    law = LagLaw(("body",), env.period_s)
    law.reset(np.zeros(3), np.zeros(3))
    gain = env.twin.analog.channel(0).identification_gain
    codes = []
    for _ in range(ref.size):
        v = law.update(np.array([5.0, 0.0, 0.0]), obs[:3] / 204.8)
        obs, _, terminated, _, info = env.step(np.array([v[0] / gain], dtype=np.float32))
        codes.append(obs[0])
    assert not terminated and info["stopped"] == ""
    assert np.max(np.abs(np.array(codes) - ref * 204.8)) <= 1.0


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="host"):
        Tasrobot0Env(host="1990")
    with pytest.raises(ValueError, match="joints"):
        Tasrobot0Env(joints=("body", "shoulder", "elbow"))
    with pytest.raises(ValueError, match="shorter than"):
        Tasrobot0Env(period_s=1e-5)

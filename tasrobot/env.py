"""The twin as a Gymnasium environment, ``tasrobot/Tasrobot0-v0`` (thesis §8.2b, §2.2a).

Importing this module registers the id, so a fresh interpreter gets the environment with
``gymnasium.make("tasrobot.env:tasrobot/Tasrobot0-v0")`` (Gymnasium 1.x imports the module
named before the colon; it loads no plugins by entry point).

The agent sits where a host program sits, at the digital control seat
(:mod:`controllers.digital.seat`, docs/decisions.md#digital-seat), and reaches the twin
only through its host door:

* observation (what the host can read): the three arm pots' ADC codes (channels 6-8) and
  the gripper pot's (channel 5), as float32 codes -2048..2047;
* action (what it can write): the Lab Master DAC volts of the seated joints (one per
  seated joint, -10..10 V, quantised to the DAC's codes); the identification path's gain
  G_id takes them to the power stage;
* one step: DAOUT, the host waits out the control period, ADIN of the four pots. The
  host time model (``host``: ``"1987"`` or ``"modern"``, said in ``info["host"]``) prices
  the I/O; a period shorter than it is refused;
* reward: minus the seated joints' distance from the goal (V); the goal (V per seated
  joint) comes from ``reset(options={"goal_v": ...})`` or is drawn from the seeded
  generator;
* termination: a seated pot past ``limit_v`` (SYSID2's guard): the drive goes to zero and
  ``info["stopped"]`` says why. ``reset(seed=s)`` builds a fresh twin seeded with ``s``:
  the same seed gives the same episode.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from controllers.digital.host_time import HOST_1987, MODERN
from thesis import DC_JOINTS
from twin.labmaster import ARM_POT_CHANNELS, CODES_PER_VOLT

__all__ = ["ENV_ID", "Tasrobot0Env"]

ENV_ID = "tasrobot/Tasrobot0-v0"
_GRIPPER_POT_CHANNEL = 5
_HOSTS = {"1987": HOST_1987, "modern": MODERN}


class Tasrobot0Env(gym.Env):
    """Tasrobot0's DC joints driven from the host's seat.

    Parameters
    ----------
    joints
        The seated DC joints (one or two: the Lab Master's DACs).
    period_s
        The control period (s).
    host
        ``"1987"`` (the thesis's PC) or ``"modern"``.
    start_codes
        POSITN codes the analog loops hold before the seat takes over (and keep on the
        joints not seated).
    rest_s
        Time at rest before the first observation (s).
    limit_v
        A seated pot past ±limit_v ends the episode.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        joints: tuple[str, ...] = ("body",),
        period_s: float = 0.005,
        host: str = "1987",
        start_codes: tuple[int, int, int] = (0, 0, 0),
        rest_s: float = 0.5,
        limit_v: float = 9.5,
    ):
        if host not in _HOSTS:
            raise ValueError(f"host must be one of {sorted(_HOSTS)}, got {host!r}")
        if not 1 <= len(joints) <= 2 or any(j not in DC_JOINTS for j in joints):
            raise ValueError(f"joints must be one or two of {DC_JOINTS}, got {joints!r}")
        self.host_model = _HOSTS[host]
        io_s = 4 * self.host_model.adc_s + len(joints) * self.host_model.dac_s
        if not period_s >= io_s:
            raise ValueError(
                f"period_s {period_s:g} s is shorter than the {io_s * 1e3:.3f} ms of I/O "
                f"the {host} host needs per step"
            )
        self.joints = tuple(joints)
        self.indices = tuple(DC_JOINTS.index(j) for j in joints)
        self.period_s, self.start_codes = float(period_s), tuple(start_codes)
        self.rest_s, self.limit_v = float(rest_s), float(limit_v)
        self.observation_space = gym.spaces.Box(-2048.0, 2047.0, shape=(4,), dtype=np.float32)
        n = len(joints)
        self.action_space = gym.spaces.Box(-10.0, 10.0, shape=(n,), dtype=np.float32)
        self.twin = None
        self.goal_v = np.zeros(n)

    def _observe(self) -> np.ndarray:
        door = self.twin.host
        codes = [door.adin(ARM_POT_CHANNELS[j]) for j in DC_JOINTS]
        codes.append(door.adin(_GRIPPER_POT_CHANNEL))
        return np.array(codes, dtype=np.float32)

    def _info(self, stopped: str = "") -> dict:
        return {
            "host": self.host_model.describe(),
            "time_s": self.twin.host.now - self._t0,
            "goal_v": self.goal_v.tolist(),
            "stopped": stopped,
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A fresh twin (seeded), at rest on the analog loops, then the seat takes over."""
        super().reset(seed=seed)
        from twin.system import Twin

        twin_seed = int(self.np_random.integers(0, 2**31 - 1))
        self.twin = Twin(seed=twin_seed, host_costs=self.host_model.costs())
        door = self.twin.host
        door.stport()
        door.positn(list(self.start_codes))
        door.wait(self.rest_s)
        for d, i in enumerate(self.indices):
            door.daout(d, 0)
            self.twin.analog.set_identification(i, True, dac_channel=d)
        goal = (options or {}).get("goal_v")
        if goal is None:
            goal = self.np_random.uniform(-5.0, 5.0, size=len(self.indices))
        self.goal_v = np.broadcast_to(np.asarray(goal, dtype=float), (len(self.indices),)).copy()
        self._t0 = door.now
        self._next = door.now + self.period_s
        self._obs = self._observe()
        return self._obs, self._info()

    def step(self, action):
        """DAOUT the action, wait the period out, ADIN the pots."""
        door = self.twin.host
        volts = np.clip(np.asarray(action, dtype=float).reshape(-1), -10.0, 10.0)
        for d, v in enumerate(volts):
            door.daout(d, int(np.clip(round(v * CODES_PER_VOLT), -2048, 2047)))
        door.wait(max(0.0, self._next - door.now))
        self._next += self.period_s
        self._obs = self._observe()
        pots = self._obs[list(self.indices)] / CODES_PER_VOLT
        reward = -float(np.sum(np.abs(self.goal_v - pots)))
        stopped = ""
        out = [self.joints[k] for k, p in enumerate(pots) if abs(p) > self.limit_v]
        if out:
            for d in range(len(self.indices)):
                door.daout(d, 0)
            stopped = f"{', '.join(out)} passed ±{self.limit_v:g} V: drive stopped"
        return self._obs, reward, bool(out), False, self._info(stopped)


gym.register(id=ENV_ID, entry_point="tasrobot.env:Tasrobot0Env", max_episode_steps=2000)

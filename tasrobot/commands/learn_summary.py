"""The text summary of a LEARN recording (§7.2b) that ``tasrobot teach`` and ``tasrobot
pendant`` print: where it went, its status, the sets taught and their codes.

Not a command (:data:`tasrobot.cli.COMMANDS` does not list it).
"""

from __future__ import annotations

__all__ = ["print_learn_summary"]


def print_learn_summary(out: dict, status_note: str = "") -> None:
    """Print a LEARN result as text, one set of codes per row.

    Parameters
    ----------
    out
        The result's ``to_dict()`` (:class:`controllers.trajectory.programs.LearnResult`).
    status_note
        Said after the status (``" (Ctrl-C)"``), or nothing.
    """
    print(f"recording      {out['path']}")
    print(f"status         {out['status']}{status_note}")
    print(f"sets taught    {out['n_taught']}")
    print(f"records        {out['n_records']} (end point: {out['end_point']})")
    print(f"teaching time  {out['duration_s']:.1f} s simulated")
    for w in out["warnings"]:
        print(f"warning        {w}")
    print("   #      body  shoulder     elbow     pitch      roll  grip")
    for i, s in enumerate(out["sets"], start=1):
        print(f"{i:4d}" + "".join(f"{v:10d}" for v in s[:5]) + f"{s[5]:6d}")

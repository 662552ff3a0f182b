"""Host programs of ch. 7 on the twin: ALIGN, OPFILE, LEARN, GO, SELFADJ (§7.1-7.2, App. B).

Every program reaches the arm only through :class:`twin.host.Host` (STPORT, DIGOUT,
POSITN, WRIST, ARMOUT, ADIN, ADSWST, DISTAT, TIMST/TIMRR, BEEP, ESC) and talks to the
person at the keyboard through a :class:`Console` (its PAUSE prompts, Y/N questions and
messages). Lab-side answers - a scripted operator, the lab assistant who flips the power
and ALIGN switches - are plugged into the console; no program touches the twin itself.
TRIM and SMOOTH, which need no arm, are in :mod:`controllers.trajectory.compiler`.

Programs and the listing details they keep:

* :func:`selfadj` - sample the arm pots (6, 7, 8), the teach arm's wrist pots (3, 4) and
  the gripper pot (5); close the gripper first if it is open (DIGOUT(2,5) until ADIN(5)
  <= 0); if body, shoulder and elbow already match send only the wrist; else send the
  wrist, then the two-point quintic (6.2c) timed with SMOOTH's limits, POSITN against
  TIMST/TIMRR.
* :func:`align` - the operator brings the wrist to its reference lines, sets the ALIGN
  switch and switches the power on; DISTAT bit 7 is polled until the +5 V rail is seen
  (``NO POWER IS DETECTED``), then DIGOUT(100, 3) and DIGOUT(150, 1) preset pitch and
  roll (docs/thesis-errata.md#wrist-latches: the listing's latches), then the switch goes back to
  OPERATE.
* :func:`opfile` - writes NAME.JOB holding the recording's name; an existing recording is
  never overwritten unless the console consents.
* :func:`learn` - SELFADJ to the teach arm, then the loop: ESC ends; sample the five
  teach pots (ADSWST, 1 kHz clock STTIMEB(2000)), convert the wrist pots to step codes
  eqs 7.2b-1/7.2b-2 as the listing computes them (:mod:`thesis`), clamped at 0 and
  changed only when they move by 2 or more (the ±1 dead-band), DISTAT GRIP and MEM,
  ARMOUT; GRIP with the gripper closed opens it for as long as the switch is held
  (DIGOUT(1,5)) and records the pot reading, GRIP with it open closes it (DIGOUT(2,5)
  until ADIN(5) <= 0) and records 0; MEM records one set per press; every set is
  acknowledged by BEEP(1); at most 50 sets; the end-point options when the first and
  last sets differ; the gripper closed before the program ends.
* :func:`go` - SELFADJ to the start, the optional wrist re-alignment (WRIST(100, 150)
  with the ALIGN switch on), the repeat count for cyclic jobs (0 = until ESC), the
  sections evaluated against TIMST/TIMRR and sent with POSITN as fast as the host
  allows, the wrist target sent at each segment start (mode K) or each section start
  (mode A), the gripper opened (GOPEN) or closed (GCLOSE) between sections, ESC as the
  emergency stop, the gripper closed at the end.

Decisions (evidence in brackets):

1. LEARN writes each set as it is recorded, flushed, in its own ``(I5,5I10,I5)`` layout,
   and rewrites the file at the end with the end-point option applied (the listing keeps
   the sets in memory and writes them only at ESC, so an interrupted session lost
   everything; the final file is the listing's, byte for byte). The file written is a
   temporary beside the recording (:mod:`files`), renamed onto it at the end or on
   Ctrl-C, so an error leaves an existing recording as it was and an interrupted
   session keeps its sets.
2. The 45-set warning comes after the 45th set (§7.2b "when 45 sets of data are
   recorded", and the message "ONLY 5 MORE MEMORIES LEFT"; the listing's ``M.NE.45``
   test fires one set early). At the 50th set teaching stops (BEEP(10)). The beeps last
   what the listing asks, not the 5 s / 10 s of the text
   (docs/thesis-errata.md#beep-durations).
3. LEARN with fewer than 2 sets ends with ``status="not_enough"`` instead of restarting
   (a scripted operator cannot be asked again); the sets are kept in the file.
4. GO checks ESC at every segment start (the listing) and every 50 ms of motion (so a
   two-point section of several seconds can be stopped); ESC stops the job where it
   is (the last command is held) and GO then closes the gripper as at its normal end.
5. GO sends the section's wrist target at the start of a two-point section in both
   modes (the listing sends it only in mode K, so in mode A a two-point section never
   turned the wrist). Between sections the gripper is set to the next section's value
   (opened to it, or closed), rather than toggled (see :mod:`controllers.trajectory.compiler`).
6. SELFADJ and GO send the segment's end point once when its time is up (the listings
   stop at the last clock reading before it; the ends are flat, so this changes the
   last command by less than one code and removes the rounding doubt).
7. Loops that wait for the arm (gripper closing, power) give up after ``timeout_s`` of
   simulated time with ``RuntimeError``/``TimeoutError`` instead of hanging.
8. GO dwells ``dwell_s`` (default ``go_program.DEFAULT_DWELL_S``) at every goal point
   before any gripper action or the next section; the listing goes straight on. The
   position servo lags its moving command (no velocity control, §2.2b), and opening the
   gripper before the arm has arrived is a move with an open gripper (§2.1c); the dwell
   also sets how alike the cycles start. Why a dwell, and why this one, from a scan of
   dwell against goal error and cycle time: docs/decisions.md#go-dwell,
   docs/decisions.md#go-dwell-scan. ``dwell_s=None`` selects :func:`settle` (poll the
   arm pots until within ``settle_tol_deg`` of the goal, or still for 3 s, or
   ``settle_timeout_s``); ``0`` is the listing. Pot codes per degree come from the
   compiled model (:func:`twin.mjcf.code_ranges.model_codes`: the pot span over the range).
9. GOPEN stops driving when the gripper pot stops rising (see :func:`gripper_open_to`).

Layout: one module per program, behind these names: :mod:`.console` (the screen and
keyboard), :mod:`.common` (the listings' shared constants and helpers: wrist codes,
GCLOSE/GOPEN, the settle wait), :mod:`.selfadj_program`, :mod:`.align_program`,
:mod:`.opfile_program`, :mod:`.learn_program`, :mod:`.go_program`.
"""

from controllers.trajectory.programs import (
    align_program,
    common,
    console,
    go_program,
    learn_program,
    opfile_program,
    selfadj_program,
)
from controllers.trajectory.programs.align_program import AlignResult, align
from controllers.trajectory.programs.common import (
    GRIP_CLOSE,
    GRIP_OFF,
    GRIP_OPEN,
    GRIPPER_POT_CHANNEL,
    MAX_SETS,
    WARN_SETS,
    WristDeadBand,
    gripper_close,
    gripper_open_to,
    settle,
    wrist_codes,
)
from controllers.trajectory.programs.console import Console
from controllers.trajectory.programs.go_program import (
    DEFAULT_DWELL_S,
    GoalVisit,
    GoLog,
    GoResult,
    GoSegment,
    GripperEvent,
    WristCommand,
    go,
    prepare_segments,
    stream_segment,
    stream_segment_python,
)
from controllers.trajectory.programs.learn_program import (
    KEPT_OLD,
    LearnResult,
    apply_end_point,
    learn,
)
from controllers.trajectory.programs.opfile_program import opfile, write_name_file
from controllers.trajectory.programs.selfadj_program import SelfAdjResult, selfadj

#: The package's names: every program module's own (each module lists them once).
__all__ = [
    *console.__all__,
    *common.__all__,
    *selfadj_program.__all__,
    *align_program.__all__,
    *opfile_program.__all__,
    *learn_program.__all__,
    *go_program.__all__,
]

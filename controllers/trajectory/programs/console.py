"""The host's screen and keyboard as the programs of ch. 7 see them (PAUSE, Y/N, messages)."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["Console"]


class Console:
    """The host's screen and keyboard as the programs see them.

    Parameters
    ----------
    answers
        Replies to questions by key (``"overwrite"``, ``"end_point"``, ``"keep_full"``,
        ``"resume"``); a missing key takes the question's default.
    on_pause
        Called with the text of every PAUSE prompt; the lab acts there (switches, poses).
    on_message
        Called with every line the program prints.
    """

    def __init__(
        self,
        answers: dict[str, str] | None = None,
        on_pause: Callable[[str], None] | None = None,
        on_message: Callable[[str], None] | None = None,
    ):
        self.answers = dict(answers or {})
        self.on_pause = on_pause
        self.on_message = on_message
        self.transcript: list[str] = []

    def say(self, text: str) -> None:
        """Print a message."""
        self.transcript.append(text)
        if self.on_message is not None:
            self.on_message(text)

    def pause(self, text: str) -> None:
        """PAUSE: show ``text`` and wait for the operator (who may act on the lab meanwhile)."""
        self.say(text)
        if self.on_pause is not None:
            self.on_pause(text)

    def ask(self, key: str, question: str, default: str) -> str:
        """A question; the answer for ``key`` or ``default``."""
        answer = self.answers.get(key, default)
        self.say(f"{question} -> {answer}")
        return answer

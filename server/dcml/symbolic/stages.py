"""The symbolic layer's stage of a model's life (see `dcml.language.facts`): "lowered", the
model's `System`, computed once per model text and shared by code generation, numeric evaluation,
analysis and the language server. Importing this module registers it."""

from __future__ import annotations

from ..language import facts
from ..language.model import Model
from . import system
from .system import System


def _lower(model: Model) -> System:
    return system.lower(model)  # looked up at each call, so a test can count the calls


LOWERED = facts.register("lowered", _lower)


def lowered(model: Model) -> System:
    """The model's symbolic system (`SymbolicError` if it cannot be lowered; not kept)."""
    return facts.get(model, LOWERED)

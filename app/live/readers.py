"""The contact and taxel readers of a world (sim.contacts, sim.tactile), made once per world
and dropped with it: the snapshot reads through them, and so do the history's frames."""

from __future__ import annotations

import weakref

from grasplab.sim.contacts import ContactReader
from grasplab.sim.tactile import TactileReader
from grasplab.sim.world import World

# One contact reader per world (its body tables), dropped with the world at a scene change.
_readers: weakref.WeakKeyDictionary[World, ContactReader] = weakref.WeakKeyDictionary()
_tactile: weakref.WeakKeyDictionary[World, TactileReader] = weakref.WeakKeyDictionary()


def contact_reader(world: World) -> ContactReader:
    """The world's contact reader, made at its first snapshot."""
    reader = _readers.get(world)
    if reader is None or reader.model is not world.model:
        reader = _readers[world] = ContactReader(world.model)
    return reader


def tactile_reader(world: World) -> TactileReader:
    """The world's taxel reader (its pads' grids), made at its first snapshot."""
    reader = _tactile.get(world)
    if reader is None or reader.model is not world.model:
        reader = _tactile[world] = TactileReader(world.model)
    return reader

"""Where the MJCF files are, and the physical constants the scenario defaults take from them.

The model files are the one home of the physics: the physics step (``arena.xml``'s
``<option timestep>``), the motor range (``robot.xml``'s ``robot`` class ``ctrlrange``) and the
hull radius (``robot.xml``'s ``hull`` geom). They are read here with the standard library's XML
parser, so that scenarios can be validated without importing MuJoCo.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from typing import NamedTuple

from masnet_mj.exceptions import MasnetError


def models_dir() -> Path:
    """Folder of the MJCF files: shipped inside the wheel, or the checkout's ``models/``."""
    packaged = Path(__file__).parent / "_models"
    if packaged.is_dir():
        return packaged
    checkout = Path(__file__).resolve().parent.parent / "models"
    if checkout.is_dir():
        return checkout
    raise MasnetError("MJCF models not found (neither masnet_mj/_models nor models/)")


class Physics(NamedTuple):
    """The physical constants of the model files.

    Attributes:
        timestep: Physics step [s].
        force_limit: Motor force limit, per axis [N].
        hull_radius: Robot hull radius [m].
    """

    timestep: float
    force_limit: float
    hull_radius: float


@functools.cache
def physics() -> Physics:
    """Read the constants once from ``arena.xml`` and ``robot.xml``."""
    folder = models_dir()
    arena = ElementTree.parse(folder / "arena.xml").getroot()
    robot = ElementTree.parse(folder / "robot.xml").getroot()
    option = arena.find("option")
    motor = robot.find(".//default[@class='robot']/motor")
    hull = robot.find(".//geom[@name='hull']")
    if option is None or motor is None or hull is None:
        raise MasnetError(f"{folder}: arena.xml or robot.xml lacks option, motor or hull")
    low, high = (float(v) for v in motor.attrib["ctrlrange"].split())
    return Physics(
        timestep=float(option.attrib["timestep"]),
        force_limit=min(-low, high),
        hull_radius=float(hull.attrib["size"].split()[0]),
    )

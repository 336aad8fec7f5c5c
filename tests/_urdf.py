"""URDF grippers written by the tests (shared by the importing, studio and reliability tests).

The two-finger hand is the library's parallel jaw (opening 0.12, fingers 0.02 x 0.10, a palm 0.02
thick) as a palm box and two fingers on prismatic joints, the right one mimicking the left.
"""

XACRO_NS = "http://www.ros.org/wiki/xacro"


def box(size="0.02 0.10 0.04"):
    """A box geometry (the default: a finger)."""
    return f'<box size="{size}"/>'


def mesh(filename):
    return f'<mesh filename="{filename}"/>'


def link(name, geometry, xyz="0 0 0.02", element="collision"):
    return (f'  <link name="{name}"><{element}><origin xyz="{xyz}"/><geometry>{geometry}</geometry>\n'
            f'  </{element}></link>\n')


PALM = link("palm", box("0.16 0.02 0.04"), xyz="0 -0.06 0.02")


def robot(body, name="hand", xacro=False):
    """A URDF (or, with ``xacro``, a xacro) document holding ``body``; ``name=None`` leaves the
    robot unnamed (an included xacro file)."""
    attrs = (f' xmlns:xacro="{XACRO_NS}"' if xacro else "") + (f' name="{name}"' if name else "")
    return f'<?xml version="1.0"?>\n<robot{attrs}>\n{body}</robot>\n'


def two_finger(right=None, right_element="collision"):
    """The two-finger hand; ``right`` is the right finger's geometry (a box like the left's by
    default, e.g. ``mesh("finger.obj")``), ``right_element`` the element holding it."""
    return robot(PALM + link("left", box()) + link("right", right or box(), element=right_element) + """\
  <joint name="left_slide" type="prismatic"><parent link="palm"/><child link="left"/><origin xyz="-0.01 0 0"/>
    <axis xyz="-1 0 0"/><limit lower="0" upper="0.07" effort="1" velocity="1"/></joint>
  <joint name="right_slide" type="prismatic"><parent link="palm"/><child link="right"/><origin xyz="0.01 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.07" effort="1" velocity="1"/><mimic joint="left_slide"/></joint>
""", name="two-finger")


def palm_and_mesh_finger(filename="finger.stl", name="hand", xacro=False):
    """The palm and one finger read from the mesh ``filename``, fixed at x = -0.06."""
    return robot(PALM + link("left", mesh(filename), xyz="-0.06 0 0.02")
                 + '  <joint name="fix" type="fixed"><parent link="palm"/><child link="left"/></joint>\n',
                 name=name, xacro=xacro)

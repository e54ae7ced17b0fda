"""A URDF as MuJoCo loads it for imp's MuJoCo peers: visuals and collisions dropped (MuJoCo would
look for the meshes; the peers add the contact shapes they need themselves), 1 kHz."""

import re

import mujoco


def load_spec(urdf_path):
    text = open(urdf_path).read()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision>.*?</collision>", "", text, flags=re.S)
    return mujoco.MjSpec.from_string(text)


def compile_spec(spec):
    model = spec.compile()
    model.opt.timestep = 1e-3
    return model

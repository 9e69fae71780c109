"""screwdq: symbolic code generation and verification for dual-quaternion screw kinematics."""

__version__ = "0.1.0"

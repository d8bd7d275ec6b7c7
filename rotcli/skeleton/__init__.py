"""Skeletons of BVH files: forward kinematics and its inverse, channel orders, position
units, tables back to BVH (docs/skeleton.md)."""

from .channels import UNITS, rewrite_orders, scale_positions
from .hierarchy import Bvh, Node, Skeleton, read_bvh
from .kinematics import World, forward, inverse
from .tables import from_table, to_table

__all__ = ["Bvh", "Node", "Skeleton", "UNITS", "World", "forward", "from_table", "inverse", "read_bvh",
           "rewrite_orders", "scale_positions", "to_table"]

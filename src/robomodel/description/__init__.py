"""Describe a robot: immutable Robot values, robot files (TOML), the safe expression parser
and exact numbers, variants of a robot, the chain's constant spatial data, the catalog."""

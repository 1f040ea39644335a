"""Mechanism families: one module per routing family, each adding only what differs."""

"""Bag tools: storage (types, writer, reader), replay timing (player), analysis, and their CLIs."""

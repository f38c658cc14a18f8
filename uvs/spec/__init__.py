"""Experiment specs: the schema, reading YAML files, value ranges, sweep variants."""

"""The gap table: its models, filter, columns and the quality light beside each fill's figure."""

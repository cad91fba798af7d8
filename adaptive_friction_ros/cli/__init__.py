"""Command-line tools: simulate, analyze, reproduce."""

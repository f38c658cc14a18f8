"""The Monte-Carlo bench: seeded starts, jobs and trials, executors, reports."""

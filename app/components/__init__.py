"""Layout pieces of the dashboard, one concern per module (no callbacks here)."""

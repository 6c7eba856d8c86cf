"""The pages of the dashboard: fleet overview, axlebox detail, alarms."""

"""The Rerun views: entities, blueprints and live streaming of the twin's runs."""

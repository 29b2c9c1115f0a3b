"""Team-level views built from every robot's state (pure: the team_monitor node is its edge)."""

"""The Live workspace: two cameras called live, the last call large, Challenge to review."""

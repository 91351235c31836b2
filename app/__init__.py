"""The courtside desktop application: main window, workspaces, view-models and workers."""

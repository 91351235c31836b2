"""The application's resources, shipped as package data: the icon, the Qt style sheet, the
freedesktop ``.desktop`` entry and the demo manifest."""

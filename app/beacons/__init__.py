"""The Beacon network workspace (analysts comparing positioning algorithms)."""

"""Small numerical tools shared by the motion and conversion code."""

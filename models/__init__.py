"""MJCF assets of the cell: the YouBot, the parts, the scene. Data only, found by path."""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent
YOUBOT_XML = MODELS_DIR / "youbot" / "youbot.xml"
YOUBOT_SCENE_XML = MODELS_DIR / "youbot" / "scene.xml"
PARTS_DIR = MODELS_DIR / "parts"

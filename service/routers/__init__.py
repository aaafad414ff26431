"""One APIRouter per module; ``service.app`` lists them in its registration tuples."""

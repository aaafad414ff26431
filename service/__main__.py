"""``python -m service``: run uvicorn with HOST, PORT and WORKERS from the environment."""

from __future__ import annotations

import uvicorn

from .settings import Settings


def main() -> None:
    s = Settings()
    uvicorn.run("service.app:create_app", factory=True, host=s.host, port=s.port, workers=s.workers)


if __name__ == "__main__":
    main()

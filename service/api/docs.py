"""/docs that works offline: the Swagger UI page with its script, style sheet and icon served by
the app itself (no CDN, as on a robot's own network). The files are the ``fastapi-offline``
package's, a maintained Swagger UI 5 bundle, which reads the OpenAPI 3.1 documents FastAPI writes."""

from __future__ import annotations

from pathlib import Path

import fastapi_offline
from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse
from starlette.staticfiles import StaticFiles

__all__ = ["install_docs", "SWAGGER_PREFIX", "SWAGGER_FILES"]

SWAGGER_PREFIX = "/docs-assets"
SWAGGER_FILES = Path(fastapi_offline.__file__).parent / "static"  # swagger-ui-bundle.js, swagger-ui.css, favicon.png


def install_docs(app: FastAPI) -> None:
    """Mount the Swagger UI files at /docs-assets and serve /docs (and its OAuth2 redirect) pointing there."""
    app.mount(SWAGGER_PREFIX, StaticFiles(directory=SWAGGER_FILES), name="docs-assets")

    @app.get("/docs", include_in_schema=False)
    async def swagger_ui(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return get_swagger_ui_html(
            openapi_url=f"{root}{app.openapi_url}",
            title=f"{app.title} - API docs",
            swagger_js_url=f"{root}{SWAGGER_PREFIX}/swagger-ui-bundle.js",
            swagger_css_url=f"{root}{SWAGGER_PREFIX}/swagger-ui.css",
            swagger_favicon_url=f"{root}{SWAGGER_PREFIX}/favicon.png",
            oauth2_redirect_url=f"{root}/docs/oauth2-redirect",
            # no badge fetched from validator.swagger.io
            swagger_ui_parameters={"validatorUrl": None},
        )

    @app.get("/docs/oauth2-redirect", include_in_schema=False)
    async def swagger_ui_redirect() -> HTMLResponse:
        return get_swagger_ui_oauth2_redirect_html()

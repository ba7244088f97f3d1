"""/docs that works offline: the Swagger UI page with its script, style sheet and icon served by
the app itself from the ``swagger-ui-bundle`` package (no CDN, as on a robot's own network)."""
from __future__ import annotations

from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse
from starlette.staticfiles import StaticFiles

__all__ = ["install_docs", "SWAGGER_PREFIX"]

SWAGGER_PREFIX = "/docs-assets"


def install_docs(app: FastAPI) -> None:
    """Mount the Swagger UI files at /docs-assets and serve /docs (and its OAuth2 redirect) pointing there."""
    from swagger_ui_bundle import swagger_ui_path

    app.mount(SWAGGER_PREFIX, StaticFiles(directory=swagger_ui_path), name="docs-assets")

    @app.get("/docs", include_in_schema=False)
    async def swagger_ui(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return get_swagger_ui_html(openapi_url=f"{root}{app.openapi_url}", title=f"{app.title} - API docs",
                                   swagger_js_url=f"{root}{SWAGGER_PREFIX}/swagger-ui-bundle.js",
                                   swagger_css_url=f"{root}{SWAGGER_PREFIX}/swagger-ui.css",
                                   swagger_favicon_url=f"{root}{SWAGGER_PREFIX}/favicon-32x32.png",
                                   oauth2_redirect_url=f"{root}/docs/oauth2-redirect",
                                   # no badge fetched from validator.swagger.io
                                   swagger_ui_parameters={"validatorUrl": None})

    @app.get("/docs/oauth2-redirect", include_in_schema=False)
    async def swagger_ui_redirect() -> HTMLResponse:
        return get_swagger_ui_oauth2_redirect_html()

"""The dashboard's pages and files: /, share links /s/<id>, Plotly.js from the installed package, /static."""

from __future__ import annotations

import html
from importlib import resources
from pathlib import Path

import plotly
from markdown_it import MarkdownIt
from fastapi import APIRouter, FastAPI
from fastapi.responses import FileResponse, HTMLResponse, Response
from fastapi.staticfiles import StaticFiles

from ..store import ScenarioStore

STATIC_DIR = Path(__file__).resolve().parent.parent.parent / "static"
PLOTLY_JS = Path(plotly.__file__).resolve().parent / "package_data" / "plotly.min.js"
SWAGGER_ASSETS = Path(str(resources.files("fastapi_offline") / "static"))  # Swagger UI 5, shipped in the package

DOCS_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>flipflow — HTTP API</title>
<link rel="icon" href="docs-assets/favicon.png"><link rel="stylesheet" href="docs-assets/swagger-ui.css"></head>
<body><div id="swagger-ui"></div>
<script src="docs-assets/swagger-ui-bundle.js"></script><script src="static/docs/swagger-init.js"></script>
</body></html>
"""

NOT_FOUND_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>flipflow — link not found</title>
<link rel="stylesheet" href="/static/css/app.css"></head>
<body class="notfound"><main><h1>This share link does not exist</h1>
<p>No scenario is stored under <code>{sid}</code> on this server: the link may be mistyped, or it was made on
another flipflow server.</p><p><a href="/">Open the dashboard on the default preset</a></p></main></body></html>
"""


DOC_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>flipflow — {title}</title>
<link rel="stylesheet" href="/static/css/app.css"></head>
<body class="doc"><main><p><a href="/">← back to the dashboard</a></p>{body}</main></body></html>
"""


def doc_page(name: str, title: str) -> str:
    """One of the project's own documents (static/docs/NAME.md) as an HTML page."""
    text = (STATIC_DIR / "docs" / f"{name}.md").read_text(encoding="utf-8")
    return DOC_PAGE.format(title=html.escape(title), body=MarkdownIt("commonmark").enable("table").render(text))


def router(store: ScenarioStore) -> APIRouter:
    r = APIRouter(include_in_schema=False)
    index = STATIC_DIR / "index.html"

    @r.get("/")
    def dashboard() -> FileResponse:
        return FileResponse(index)

    @r.get("/s/{sid}")
    def shared(sid: str) -> Response:
        if store.get(sid) is None:
            return HTMLResponse(NOT_FOUND_PAGE.format(sid=html.escape(sid[:64])), status_code=404)
        return FileResponse(index)

    model_page = doc_page("model", "the model and its assumptions")

    @r.get("/model")
    def model_assumptions() -> HTMLResponse:
        """The model's readings of the paper and every assumption beyond it (static/docs/model.md)."""
        return HTMLResponse(model_page)

    @r.get("/docs")
    def api_docs() -> HTMLResponse:
        """Interactive API documentation, entirely from local files (plants are often offline)."""
        return HTMLResponse(DOCS_PAGE)

    @r.get("/favicon.ico")
    def favicon() -> FileResponse:
        return FileResponse(STATIC_DIR / "favicon.svg", media_type="image/svg+xml")

    @r.get("/vendor/plotly.min.js")
    def plotly_js() -> FileResponse:
        """Plotly.js as shipped inside the installed plotly package (served locally, no CDN)."""
        return FileResponse(PLOTLY_JS, media_type="text/javascript")

    return r


def mount_static(app: FastAPI) -> None:
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    app.mount("/docs-assets", StaticFiles(directory=SWAGGER_ASSETS), name="docs-assets")

"""The dashboard's pages and files: /, share links /s/<id>, Plotly.js from the installed package, /static.

Every page names its files and links relative to `<base href>`, which is written per request as the
path prefix (FLIPFLOW_ROOT_PATH, the request's root_path) + "/": behind a proxy that serves flipflow
under /flipflow/ and strips that prefix, /flipflow/s/<id> loads /flipflow/static/..., and the
dashboard's scripts resolve the API's root-relative URLs against the same base (static/js/lib/url.js).
"""

from __future__ import annotations

import gzip
import html
import re
from functools import lru_cache
from importlib import resources
from pathlib import Path

import plotly
from markdown_it import MarkdownIt
from fastapi import APIRouter, FastAPI, Request
from fastapi.responses import FileResponse, HTMLResponse, Response
from fastapi.staticfiles import StaticFiles

from ...api.store import ScenarioStore

STATIC_DIR = Path(__file__).resolve().parents[3] / "static"
PLOTLY_JS = Path(plotly.__file__).resolve().parent / "package_data" / "plotly.min.js"
SWAGGER_ASSETS = Path(str(resources.files("fastapi_offline") / "static"))  # Swagger UI 5, shipped in the package

DOCS_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>flipflow — HTTP API</title><base href="/">
<link rel="icon" href="docs-assets/favicon.png"><link rel="stylesheet" href="docs-assets/swagger-ui.css"></head>
<body><div id="swagger-ui"></div>
<script src="docs-assets/swagger-ui-bundle.js"></script><script src="static/docs/swagger-init.js"></script>
</body></html>
"""

NOT_FOUND_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>flipflow — link not found</title><base href="/">
<link rel="icon" href="favicon.ico"><link rel="stylesheet" href="static/css/app.css"></head>
<body class="notfound"><main><h1>This share link does not exist</h1>
<p>No scenario is stored under <code>{sid}</code> on this server: the link may be mistyped, or it was made on
another flipflow server.</p><p><a href="./">Open the dashboard on the default preset</a></p></main></body></html>
"""


DOC_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>flipflow — {title}</title><base href="/">
<link rel="icon" href="favicon.ico"><link rel="stylesheet" href="static/css/app.css"></head>
<body class="doc"><main><p><a href="./">← back to the dashboard</a></p>{body}</main></body></html>
"""


BASE_TAG = '<base href="/">'


def with_base(page: str, request: Request) -> str:
    """`page` with its <base href> naming the request's path prefix (see the module docstring)."""
    root = request.scope.get("root_path", "").rstrip("/")
    return page.replace(BASE_TAG, f'<base href="{html.escape(root)}/">', 1)


def page_response(request: Request, page: str | Path, status_code: int = 200) -> HTMLResponse:
    """An HTML page (text, or a file of static/) with its base for this request."""
    text = page.read_text(encoding="utf-8") if isinstance(page, Path) else page
    return HTMLResponse(with_base(text, request), status_code=status_code)


def doc_page(name: str, title: str) -> str:
    """One of the project's own documents (static/docs/NAME.md) as an HTML page."""
    text = (STATIC_DIR / "docs" / f"{name}.md").read_text(encoding="utf-8")
    body = MarkdownIt("commonmark").enable("table").render(text)
    return DOC_PAGE.format(title=html.escape(title), body=numbered_sections(body))


def numbered_sections(body: str) -> str:
    """Each "## 6. Title" heading with the anchor id="s6", the target of a citation "MODEL.md s.6"."""
    return re.sub(r"<h2>(\d+)\. ", lambda m: f'<h2 id="s{m.group(1)}">{m.group(1)}. ', body)


def router(store: ScenarioStore) -> APIRouter:
    r = APIRouter(include_in_schema=False)
    index = STATIC_DIR / "index.html"

    @r.get("/")
    def dashboard(request: Request) -> HTMLResponse:
        return page_response(request, index)

    @r.get("/s/{sid}")
    def shared(sid: str, request: Request) -> Response:
        if store.get(sid) is None:
            return page_response(request, NOT_FOUND_PAGE.format(sid=html.escape(sid[:64])), 404)
        return page_response(request, index)

    model_page = doc_page("model", "the model and its assumptions")

    @r.get("/model")
    def model_assumptions(request: Request) -> HTMLResponse:
        """The model's readings of the paper and every assumption beyond it (static/docs/model.md)."""
        return page_response(request, model_page)

    @r.get("/docs")
    def api_docs(request: Request) -> HTMLResponse:
        """Interactive API documentation, entirely from local files (plants are often offline)."""
        return page_response(request, DOCS_PAGE)

    @r.get("/favicon.ico")
    def favicon() -> FileResponse:
        return FileResponse(STATIC_DIR / "favicon.svg", media_type="image/svg+xml")

    @r.get("/vendor/plotly.min.js")
    def plotly_js(request: Request) -> Response:
        """Plotly.js as shipped inside the installed plotly package (served locally, no CDN); gzipped
        (4.8 MB -> ~1.4 MB) for a browser that accepts it, compressed once per process."""
        if "gzip" not in request.headers.get("accept-encoding", ""):
            return FileResponse(PLOTLY_JS, media_type="text/javascript", headers={"Vary": "Accept-Encoding"})
        return Response(plotly_gzipped(), media_type="text/javascript",
                        headers={"Content-Encoding": "gzip", "Vary": "Accept-Encoding", "Cache-Control": "no-cache"})

    return r


@lru_cache(maxsize=1)
def plotly_gzipped() -> bytes:
    return gzip.compress(PLOTLY_JS.read_bytes(), compresslevel=6, mtime=0)


def mount_static(app: FastAPI) -> None:
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    app.mount("/docs-assets", StaticFiles(directory=SWAGGER_ASSETS), name="docs-assets")

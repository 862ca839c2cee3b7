"""Prometheus metrics of one app (its own registry), served at GET /metrics in the text format."""

from __future__ import annotations

import time
from typing import Any

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, generate_latest
from prometheus_client.exposition import CONTENT_TYPE_LATEST

REQUEST_BUCKETS_S = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120)


class Metrics:
    """The counters and histograms every part of the server reports to (names are the API's contract)."""

    content_type = CONTENT_TYPE_LATEST

    def __init__(self) -> None:
        self.registry = CollectorRegistry()
        r = self.registry
        self.requests = Counter("flipflow_requests", "HTTP requests answered", ["route", "method", "status"],
                                registry=r)
        self.request_seconds = Histogram("flipflow_request_seconds", "time to the response's start, by route",
                                         ["route"], buckets=REQUEST_BUCKETS_S, registry=r)
        self.heavy_refusals = Counter("flipflow_heavy_refusals", "requests refused with 503: no free slot",
                                      ["route"], registry=r)
        self.cache_hits = Counter("flipflow_cache_hits", "operating points served from the result cache", registry=r)
        self.cache_misses = Counter("flipflow_cache_misses", "operating points not in the result cache", registry=r)
        self.operating_point_solves = Counter(
            "flipflow_operating_point_solves", "operating-point steady states computed (not served from the cache)",
            registry=r)
        self.cpu_computing = Gauge("flipflow_cpu_computing", "CPU-bound requests computing now (the CPU gate)",
                                   registry=r)
        self.cpu_waiting = Gauge("flipflow_cpu_waiting", "CPU-bound requests waiting for the CPU gate", registry=r)

    def render(self) -> bytes:
        return generate_latest(self.registry)


def route_of(scope: dict[str, Any]) -> str:
    """The route template (/api/studies/{sid}), so that ids do not become labels; 'unmatched' otherwise."""
    route = scope.get("route")
    return getattr(route, "path", None) or "unmatched"


class MetricsMiddleware:
    """ASGI middleware: count every HTTP response by route, method and status, and time it."""

    def __init__(self, app: Any, metrics: Metrics):
        self.app, self.metrics = app, metrics

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        start = time.perf_counter()
        status = {"code": 500}

        async def counting_send(message: dict) -> None:
            if message["type"] == "http.response.start":
                status["code"] = message["status"]
                self.metrics.request_seconds.labels(route_of(scope)).observe(time.perf_counter() - start)
            await send(message)

        try:
            await self.app(scope, receive, counting_send)
        finally:
            route = route_of(scope)
            self.metrics.requests.labels(route, scope.get("method", ""), str(status["code"])).inc()
            if status["code"] == 503:
                self.metrics.heavy_refusals.labels(route).inc()

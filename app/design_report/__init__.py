"""One design's report as HTML or PDF."""

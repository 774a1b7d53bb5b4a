"""Campaigns: thousands of randomized workers per cell, every (draw, law) a Dask task.

- ``spec``: ``CampaignSpec`` (YAML dataclasses) and ``load_campaign``;
- ``draw``: ``draw_scenario(spec, base, index)``, a scenario from (seed, index) alone;
- ``runner``: ``run_campaign`` on a ``LocalCluster`` or a scheduler's cluster, resumable;
- ``report``: the Markdown summary, histograms and the worst draws as scenario files;
- ``command``: ``hrc-drake campaign spec.yaml [--scheduler ADDRESS] [--workers N] [--output DIR]``.
"""

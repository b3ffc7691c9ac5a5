"""Development tools of the repository (the docs site's build hooks and checks); not installed."""

"""Who drives and walks, and how: routes, IDM car following, signals, parking manoeuvres, pedestrians."""

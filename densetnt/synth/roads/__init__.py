"""Road networks: layouts, roads, junctions and roundabouts, the lane network and its conflicts."""

"""Graph tools on a topology representing network's edges (an E x 2 array, i < j).

The seed (section on Voronoi and Delaunay) lists what a Delaunay graph buys:
shortest paths, the Euclidean minimum spanning tree, nearest-neighbour
search and piecewise-linear interpolation; plus the exact reference the
learned graph is validated against (the induced Delaunay triangulation).
"""

from .edges import canonical_edges, edge_lengths, to_networkx, to_sparse
from .delaunay import (delaunay_edges, edge_precision_recall, graph_topographic_error,
                       induced_delaunay_edges)
from .paths import astar_path, path_length, shortest_path, smooth_path
from .mst import minimum_spanning_tree_edges
from .search import greedy_knn, greedy_nearest
from .interpolate import GraphInterpolator
from .dimension import local_dimension, mean_degree

__all__ = [
    "canonical_edges", "edge_lengths", "to_networkx", "to_sparse",
    "delaunay_edges", "edge_precision_recall", "graph_topographic_error", "induced_delaunay_edges",
    "astar_path", "path_length", "shortest_path", "smooth_path",
    "minimum_spanning_tree_edges",
    "greedy_knn", "greedy_nearest",
    "GraphInterpolator",
    "local_dimension", "mean_degree",
]

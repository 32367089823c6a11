"""Mathematics at the bottom: the groups SE(2) and SO(3), small dense linear algebra, and the
compilation settings every numerical kernel shares. Knows nothing of the snake."""

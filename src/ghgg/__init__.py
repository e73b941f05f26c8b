"""ghgg: Graph-Based Hindsight Goal Generation (G-HGG), HGG and HER on MuJoCo Fetch scenes with obstacles."""

__version__ = "0.1.0"

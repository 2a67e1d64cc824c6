"""The maps that come with navmem, as plain-text files (installed as ``navmem_maps``).

Load one with ``navmem.load_map(NAME)``; ``navmem maps`` lists them.
"""

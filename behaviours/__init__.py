"""navmem's behaviour plugins (installed as ``navmem_behaviours``).

One passive module per lower-level behaviour of the paper; navmem's
coordinator discovers them by scanning this package. The behaviours come with
the learning core (see the project's issues); the folder is here so the
package layout is complete from the start.
"""

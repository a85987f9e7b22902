"""What the multi-objective BBOs share: the non-dominated archive every child is offered to."""
from __future__ import annotations

from .archive import ARCHIVE_SIZE, TRUNCATION, Archive, ArchiveOwner
from .bbo import BBOOperators


class MOBBOOperators(ArchiveOwner, BBOOperators):
    """The archive of VEBBO and NSBBO (a mixin of a ParetoAlgorithm); its front is the result."""

    PARAMS = {'archive_size': ARCHIVE_SIZE, 'truncation': TRUNCATION}

    def _setup(self) -> None:
        self.archive = Archive(self.params['archive_size'], self.n_var, self.n_obj, self._protected(),
                               self.params['truncation'])
        self.X = self.F = None

"""Pictures: reflection colour, curve figures, renders of run folders (matplotlib, pyvista)."""

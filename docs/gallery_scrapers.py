"""An image scraper for the gallery (``sphinx_gallery_conf["image_scrapers"]`` in ``conf.py``)."""

from __future__ import annotations


def detached_figures(block, block_vars, gallery_conf, **kwargs):
    """Image scraper of the Matplotlib figures an example holds that ``pyplot`` does not.

    The package's figure functions (``plot_fit``, ``plot_profile``, ...) return figures of
    their own, outside ``pyplot``; each one held in a variable of the example is saved once,
    after the block that made it.  It runs before the ``matplotlib`` scraper, which saves
    and closes the figures that ``pyplot`` holds: those are marked here and left to it.
    """
    from matplotlib import _pylab_helpers
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    for manager in _pylab_helpers.Gcf.get_all_fig_managers():
        manager.canvas.figure._gallery_saved = True
    paths = []
    for value in list(block_vars["example_globals"].values()):
        if isinstance(value, Figure) and not getattr(value, "_gallery_saved", False):
            path = next(block_vars["image_path_iterator"])
            value.savefig(path)
            value._gallery_saved = True
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])

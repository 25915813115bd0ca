"""Reports: the presentation layer — the HTML report (:mod:`.report`), its figures (:mod:`.figures`), the
animation (:mod:`.animation`) and the formulations' side-by-side page (:mod:`.compare_page`). Reads solution
folders; never computes a mechanics quantity of its own (those come from :mod:`collocate.gait`)."""

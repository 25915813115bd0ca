"""Parse ``.osim`` XML with :mod:`xml.etree.ElementTree`, remembering each element's source line.

No OpenSim package is involved. :class:`OsimXml` wraps the tree and builds ``where`` strings for
:class:`~collocate.errors.ModelError` such as ``"line 120, <CustomJoint name='knee_r'>"``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from xml.parsers import expat

import numpy as np

from ..errors import ModelError


class OsimXml:
    """An OpenSim document: ``root`` (the ``<Model>`` element), ``source`` (path or ``None``) and line numbers."""

    def __init__(self, text: str, source=None):
        self.source = source
        self._lines: dict[ET.Element, int] = {}
        document = self._parse(text)
        model = document if document.tag == "Model" else document.find("Model")
        if model is None:
            raise ModelError("no <Model> element: not an OpenSim model file", source=source)
        version = int(document.get("Version", "40000")) if document.tag == "OpenSimDocument" else 40000
        if version < 40000:
            raise ModelError(
                f"OpenSimDocument Version={version} (OpenSim 3 format) is not supported; "
                "open and re-save the model with OpenSim 4",
                source=source,
                where=self.where(document),
            )
        self.root = model

    def _parse(self, text: str) -> ET.Element:
        builder = ET.TreeBuilder()
        parser = expat.ParserCreate()

        def start(tag, attrs):
            self._lines[builder.start(tag, attrs)] = parser.CurrentLineNumber

        parser.StartElementHandler = start
        parser.EndElementHandler = builder.end
        parser.CharacterDataHandler = builder.data
        try:
            parser.Parse(text, True)
        except expat.ExpatError as exc:
            raise ModelError(f"not well-formed XML: {exc}", source=self.source) from None
        return builder.close()

    def where(self, el: ET.Element) -> str:
        """``"line N, <Tag name='x'>"`` for error messages."""
        name = el.get("name")
        tag = f"<{el.tag} name='{name}'>" if name is not None else f"<{el.tag}>"
        line = self._lines.get(el)
        return f"line {line}, {tag}" if line is not None else tag

    def error(self, el: ET.Element, message: str) -> ModelError:
        return ModelError(message, source=self.source, where=self.where(el))

    # --- typed child access -------------------------------------------------------------------------
    def text(self, el: ET.Element, child: str, default: str | None = None) -> str:
        node = el.find(child)
        if node is None or node.text is None or not node.text.strip():
            if default is None:
                raise self.error(el, f"missing <{child}>")
            return default
        return node.text.strip()

    def floats(self, el: ET.Element, child: str, n: int | None = None, default: str | None = None) -> np.ndarray:
        raw = self.text(el, child, default)
        try:
            values = np.array([float(v) for v in raw.split()], dtype=float)
        except ValueError:
            raise self.error(el.find(child) if el.find(child) is not None else el, f"<{child}> is not numeric: {raw!r}")
        if n is not None and values.size != n:
            raise self.error(el, f"<{child}> must have {n} numbers, has {values.size}")
        return values

    def flag(self, el: ET.Element, child: str, default: bool = False) -> bool:
        return self.text(el, child, "true" if default else "false").lower() in ("true", "1")

    def objects(self, set_name: str) -> list[ET.Element]:
        """Children of ``<SET><objects>`` (e.g. ``BodySet``), empty when absent."""
        objects = self.root.find(f"{set_name}/objects")
        return list(objects) if objects is not None else []

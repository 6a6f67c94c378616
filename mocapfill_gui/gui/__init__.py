"""All Qt code: a thin layer over the Qt-free core (take, review session) and engine (fills).

pyqtgraph.opengl caches compiled shader programs globally, so every GL widget must share
one set of GL resources: ask Qt for shared contexts before the application exists.
"""

from PySide6 import QtCore, QtWidgets

if QtWidgets.QApplication.instance() is None:
    QtCore.QCoreApplication.setAttribute(QtCore.Qt.ApplicationAttribute.AA_ShareOpenGLContexts, True)

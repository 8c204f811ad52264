import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_PACKAGE = os.path.dirname(HERE)
if SOURCE_PACKAGE not in sys.path:
    sys.path.append(SOURCE_PACKAGE)

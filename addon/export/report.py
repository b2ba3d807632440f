"""Messages for the artist collected while exporting."""
from dataclasses import dataclass, field


class ExportError(Exception):
    """The scene cannot be rendered; the message says why and what to do."""


@dataclass
class Report:
    warnings: list = field(default_factory=list)
    infos: list = field(default_factory=list)

    def warn(self, message: str):
        if message not in self.warnings:
            self.warnings.append(message)

    def info(self, message: str):
        if message not in self.infos:
            self.infos.append(message)
